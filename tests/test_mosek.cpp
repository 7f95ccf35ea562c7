// The optional MOSEK backend. Where no licence exists (the reference machine) the tests check
// that it says so clearly and that the benchmark-facing errors carry MOSEK's own reason;
// where one exists, its solution must satisfy the QP's KKT conditions like every backend.
#include "test_helpers.hpp"

namespace turboadmm {
namespace {

TEST(Mosek, AvailabilityNamesLibraryAndReason) {
  const MosekAvailability a = mosek_availability();
  EXPECT_FALSE(a.library.empty());
  if (a.available) {
    EXPECT_TRUE(a.reason.empty());
  } else {
    EXPECT_FALSE(a.reason.empty());
    // Either the library is missing or it loaded and MOSEK refused the licence.
    const bool no_library = a.reason.find("cannot load") != std::string::npos;
    const bool no_licence = a.reason.find("licence") != std::string::npos && !a.version.empty();
    EXPECT_TRUE(no_library || no_licence) << a.reason;
  }
}

TEST(Mosek, MissingLibraryIsReportedNotFatal) {
  const MosekAvailability a = mosek_availability("/nonexistent/libmosek64.so");
  // A library loaded earlier in this process is reused; otherwise the path must be named.
  if (a.version.empty()) EXPECT_NE(a.reason.find("/nonexistent/libmosek64.so"), std::string::npos) << a.reason;
}

TEST(Mosek, SetupThrowsUnavailableWithReasonOrSolves) {
  const Problem p = make_crossing(3, 0);
  MosekBackend backend;
  if (!mosek_availability().available) {
    try {
      backend.setup(p);
      FAIL() << "setup succeeded without MOSEK";
    } catch (const SolverUnavailableError& e) {
      EXPECT_EQ(e.solver(), "mosek");
      EXPECT_NE(std::string(e.what()).find(mosek_availability().reason), std::string::npos) << e.what();
    }
    return;  // the solve below needs a licence
  }
  backend.setup(p);
  const Linearization lin = test::first_linearization(p);
  const QpSolveResult r = backend.solve(lin, reference_trajectory(p));
  ASSERT_EQ(r.info.status, Status::Solved) << r.info.solver_status;
  CentralizedQpBuilder builder(p);
  test::expect_kkt(builder.update(lin), r);
}

TEST(Mosek, SettingsAreValidated) {
  MosekSettings s;
  s.threads = 0;
  test::expect_invalid([&] { MosekBackend{s}; }, "mosek.threads", ">= 1");
  test::expect_invalid([] { make_backend("mosek:tol_pfeas=0"); }, "mosek.tol", "> 0");
}

}  // namespace
}  // namespace turboadmm
