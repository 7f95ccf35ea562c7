#pragma once
// The part of MOSEK's C API (Optimizer API for C, version 10/11, docs.mosek.com/latest/capi)
// that MosekBackend uses, declared here as function-pointer types and resolved with dlopen:
// the PyPI wheel ships libmosek64 without mosek.h, and loading at run time keeps MOSEK an
// optional dependency. Constants are the documented enum values. Internal header.

#include <cstdint>
#include <string>

namespace turboadmm::mosek {

using Env = void*;   // MSKenv_t
using Task = void*;  // MSKtask_t
using Int = std::int32_t;
using Res = int;     // MSKrescodee

// Enum values (MSKboundkeye, MSKsoltypee, MSKsolstae, MSKobjsensee, MSKfeaturee, parameters).
constexpr int kBoundLower = 0, kBoundUpper = 1, kBoundFixed = 2, kBoundFree = 3, kBoundRanged = 4;
constexpr int kSolutionInteriorPoint = 0;
constexpr int kSolStaOptimal = 1, kSolStaPrimInfeasCer = 5, kSolStaDualInfeasCer = 6;
constexpr int kMinimize = 0;
constexpr int kFeaturePts = 0;
constexpr int kIparLog = 34, kIparIntpntMaxIterations = 20, kIparNumThreads = 100;
constexpr int kDparIntpntQoTolDfeas = 22, kDparIntpntQoTolPfeas = 26, kDparIntpntQoTolRelGap = 27;
constexpr int kIinfIntpntIter = 17;
constexpr Res kOk = 0, kTrmMaxIterations = 100000, kTrmStall = 100006;
constexpr int kMaxStringLength = 1024;  // MSK_MAX_STR_LEN

struct Api {
  Res (*makeenv)(Env* env, const char* dbgfile);
  Res (*deleteenv)(Env* env);
  Res (*checkoutlicense)(Env env, int feature);
  Res (*getversion)(Int* major, Int* minor, Int* revision);
  Res (*getcodedesc)(Res code, char* symname, char* description);
  Res (*maketask)(Env env, Int maxnumcon, Int maxnumvar, Task* task);
  Res (*deletetask)(Task* task);
  Res (*appendvars)(Task task, Int num);
  Res (*appendcons)(Task task, Int num);
  Res (*putcfix)(Task task, double cfix);
  Res (*putcslice)(Task task, Int first, Int last, const double* c);
  Res (*putvarboundslice)(Task task, Int first, Int last, const int* bk, const double* bl, const double* bu);
  Res (*putconboundslice)(Task task, Int first, Int last, const int* bk, const double* bl, const double* bu);
  Res (*putaijlist)(Task task, Int num, const Int* subi, const Int* subj, const double* val);
  Res (*putqobj)(Task task, Int numqonz, const Int* subi, const Int* subj, const double* val);
  Res (*putobjsense)(Task task, int sense);
  Res (*putintparam)(Task task, int param, Int value);
  Res (*putdouparam)(Task task, int param, double value);
  Res (*optimizetrm)(Task task, Res* trmcode);
  Res (*getsolsta)(Task task, int whichsol, int* solsta);
  Res (*getxx)(Task task, int whichsol, double* xx);
  Res (*gety)(Task task, int whichsol, double* y);
  Res (*getslx)(Task task, int whichsol, double* slx);
  Res (*getsux)(Task task, int whichsol, double* sux);
  Res (*getintinf)(Task task, int item, Int* value);
};

// Loads `library` once per process (later calls with another path reuse the first one).
// Returns nullptr and sets `error` when the library or one of its symbols is missing.
const Api* load(const std::string& library, std::string& error);

// "MSK_RES_ERR_MISSING_LICENSE_FILE (1008): <MOSEK's description>".
std::string describe(const Api& api, Res code);

}  // namespace turboadmm::mosek
