// Breakline core -- a tiny self-contained test harness (no external framework).
//
// Usage (one test executable = one .cpp that includes this header):
//
//   #include "check.hpp"
//   TEST_CASE(addition_works) {
//     CHECK(1 + 1 == 2);
//     CHECK_EQ(2 * 2, 4);
//     REQUIRE(ptr != nullptr);        // on failure: stop this test case
//     CHECK_NEAR(0.1 + 0.2, 0.3, 1e-12);
//     CHECK_MSG(x > 0, "x=" << x);      // extra context streamed on failure
//   }
//
// The header defines main() unless BL_CHECK_NO_MAIN is defined (define it in
// all but one translation unit if a test executable has several).  main runs
// every registered test case in registration order (or only those whose name
// contains argv[1]), catches exceptions, prints each failure with file:line,
// and prints "N passed, M failed" (test cases) as its very last line.  The
// exit code is nonzero iff any test case failed or no test case ran.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace bltest {

struct TestCase {
  const char* name;
  void (*fn)();
};

inline std::vector<TestCase>& registry() {
  static std::vector<TestCase> r;
  return r;
}

struct State {
  long checks = 0;
  long failed_checks = 0;
  bool current_failed = false;
  const char* current = "";
};

inline State& state() {
  static State s;
  return s;
}

struct Registrar {
  Registrar(const char* name, void (*fn)()) { registry().push_back({name, fn}); }
};

// Thrown by REQUIRE to abandon the current test case.
struct RequireFailed {};

inline void report_failure(const char* file, int line, const std::string& what) {
  State& s = state();
  ++s.failed_checks;
  s.current_failed = true;
  // Avoid flooding: print the first 20 failures of each test case in full.
  static const char* last = nullptr;
  static int count = 0;
  if (last != s.current) {
    last = s.current;
    count = 0;
  }
  if (++count <= 20) {
    std::cout << file << ":" << line << ": FAILED in " << s.current << ": " << what << "\n";
  } else if (count == 21) {
    std::cout << "  (further failures in " << s.current << " suppressed)\n";
  }
}

inline bool check(bool ok, const char* file, int line, const std::string& what) {
  ++state().checks;
  if (!ok) report_failure(file, line, what);
  return ok;
}

template <class T>
std::string show(const T& v) {
  std::ostringstream os;
  if constexpr (requires(std::ostream& o, const T& x) { o << x; }) {
    os.precision(17);
    os << v;
  } else {
    os << "<unprintable>";
  }
  return os.str();
}

template <class A, class B>
bool check_eq(const A& a, const B& b, const char* ea, const char* eb, const char* file, int line) {
  const bool ok = (a == b);
  if (!ok) {
    return check(false, file, line,
                 std::string(ea) + " == " + eb + "  (" + show(a) + " vs " + show(b) + ")");
  }
  return check(true, file, line, "");
}

inline int run_all(int argc, char** argv) {
  const char* filter = argc > 1 ? argv[1] : nullptr;
  int passed = 0, failed = 0;
  State& s = state();
  for (const TestCase& t : registry()) {
    if (filter && !std::strstr(t.name, filter)) continue;
    s.current = t.name;
    s.current_failed = false;
    try {
      t.fn();
    } catch (const RequireFailed&) {
      // already reported
    } catch (const std::exception& ex) {
      report_failure(__FILE__, __LINE__, std::string("uncaught exception: ") + ex.what());
    } catch (...) { report_failure(__FILE__, __LINE__, "uncaught non-std exception"); }
    if (s.current_failed) {
      ++failed;
      std::cout << "[FAIL] " << t.name << "\n";
    } else {
      ++passed;
      std::cout << "[ ok ] " << t.name << "\n";
    }
  }
  std::cout << s.checks << " checks, " << s.failed_checks << " failed checks\n";
  std::cout << passed << " passed, " << failed << " failed" << std::endl;
  return (failed != 0 || passed == 0) ? 1 : 0;
}

}  // namespace bltest

#define BLTEST_CAT2(a, b) a##b
#define BLTEST_CAT(a, b) BLTEST_CAT2(a, b)

#define TEST_CASE(name)                                                                          \
  static void BLTEST_CAT(bltest_fn_, name)();                                                    \
  static const ::bltest::Registrar BLTEST_CAT(bltest_reg_, name){#name,                          \
                                                                 &BLTEST_CAT(bltest_fn_, name)}; \
  static void BLTEST_CAT(bltest_fn_, name)()

#define CHECK(cond) ::bltest::check(static_cast<bool>(cond), __FILE__, __LINE__, #cond)

#define CHECK_MSG(cond, msg)                                           \
  do {                                                                 \
    const bool bltest_ok_ = static_cast<bool>(cond);                   \
    std::ostringstream bltest_os_;                                     \
    if (!bltest_ok_) bltest_os_ << #cond << "  [" << msg << "]";       \
    ::bltest::check(bltest_ok_, __FILE__, __LINE__, bltest_os_.str()); \
  } while (0)

#define CHECK_EQ(a, b) ::bltest::check_eq((a), (b), #a, #b, __FILE__, __LINE__)

#define CHECK_NEAR(a, b, tol)                                            \
  do {                                                                   \
    const double bltest_a_ = (a), bltest_b_ = (b), bltest_t_ = (tol);    \
    CHECK_MSG(std::fabs(bltest_a_ - bltest_b_) <= bltest_t_,             \
              bltest_a_ << " vs " << bltest_b_ << " tol " << bltest_t_); \
  } while (0)

#define REQUIRE(cond)                                  \
  do {                                                 \
    if (!CHECK(cond)) throw ::bltest::RequireFailed{}; \
  } while (0)

#ifndef BL_CHECK_NO_MAIN
int main(int argc, char** argv) { return ::bltest::run_all(argc, argv); }
#endif
