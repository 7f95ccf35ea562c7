#include "backends/centralized/mosek_api.hpp"

#include <dlfcn.h>

#include <mutex>

namespace turboadmm::mosek {

namespace {

template <class Fn>
bool resolve(void* handle, const char* symbol, Fn& fn, std::string& error) {
  fn = reinterpret_cast<Fn>(dlsym(handle, symbol));
  if (!fn && error.empty()) error = std::string("symbol ") + symbol + " not found";
  return fn != nullptr;
}

bool resolve_all(void* h, Api& a, std::string& e) {
  bool ok = true;
  ok &= resolve(h, "MSK_makeenv", a.makeenv, e);
  ok &= resolve(h, "MSK_deleteenv", a.deleteenv, e);
  ok &= resolve(h, "MSK_checkoutlicense", a.checkoutlicense, e);
  ok &= resolve(h, "MSK_getversion", a.getversion, e);
  ok &= resolve(h, "MSK_getcodedesc", a.getcodedesc, e);
  ok &= resolve(h, "MSK_maketask", a.maketask, e);
  ok &= resolve(h, "MSK_deletetask", a.deletetask, e);
  ok &= resolve(h, "MSK_appendvars", a.appendvars, e);
  ok &= resolve(h, "MSK_appendcons", a.appendcons, e);
  ok &= resolve(h, "MSK_putcfix", a.putcfix, e);
  ok &= resolve(h, "MSK_putcslice", a.putcslice, e);
  ok &= resolve(h, "MSK_putvarboundslice", a.putvarboundslice, e);
  ok &= resolve(h, "MSK_putconboundslice", a.putconboundslice, e);
  ok &= resolve(h, "MSK_putaijlist", a.putaijlist, e);
  ok &= resolve(h, "MSK_putqobj", a.putqobj, e);
  ok &= resolve(h, "MSK_putobjsense", a.putobjsense, e);
  ok &= resolve(h, "MSK_putintparam", a.putintparam, e);
  ok &= resolve(h, "MSK_putdouparam", a.putdouparam, e);
  ok &= resolve(h, "MSK_optimizetrm", a.optimizetrm, e);
  ok &= resolve(h, "MSK_getsolsta", a.getsolsta, e);
  ok &= resolve(h, "MSK_getxx", a.getxx, e);
  ok &= resolve(h, "MSK_gety", a.gety, e);
  ok &= resolve(h, "MSK_getslx", a.getslx, e);
  ok &= resolve(h, "MSK_getsux", a.getsux, e);
  ok &= resolve(h, "MSK_getintinf", a.getintinf, e);
  return ok;
}

}  // namespace

const Api* load(const std::string& library, std::string& error) {
  static std::mutex mutex;
  static Api api;
  static bool loaded = false;
  static std::string load_error;
  std::lock_guard<std::mutex> lock(mutex);
  if (!loaded && load_error.empty()) {
    void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      error = std::string("cannot load ") + library + ": " + (why ? why : "unknown error");
      return nullptr;  // not cached: a later call may name a library that exists
    }
    if (resolve_all(handle, api, load_error)) loaded = true;
  }
  if (!loaded) error = load_error;
  return loaded ? &api : nullptr;
}

std::string describe(const Api& api, Res code) {
  char symbol[kMaxStringLength] = {0}, text[kMaxStringLength] = {0};
  if (api.getcodedesc(code, symbol, text) != kOk) return "MOSEK response code " + std::to_string(code);
  return std::string(symbol) + " (" + std::to_string(code) + "): " + text;
}

}  // namespace turboadmm::mosek
