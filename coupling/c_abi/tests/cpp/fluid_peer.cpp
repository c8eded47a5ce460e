// C++ fluid side for the cross-language round-trip test: talks to a Rust DEM process through
// coupling.h, sends the exact patterns of coupling::selftest (re-implemented here), checks every
// value the DEM sends back, and checks the library installed no signal handlers and left the
// floating-point environment (with traps enabled, as OpenFOAM does) untouched.
// Usage: fluid_peer RUN NX NY NZ STEPS
#include "coupling.h"

#include <cfenv>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

static double fraction(uint64_t i) { return i % 7 == 3 ? 0.0 : double((i % 4) + 1) * 0.25; }
static double fluid_value(uint64_t k, uint64_t c, uint64_t i) {
  return double(k) * 1024.0 + double(c) * 128.0 + double(i % 4096) * 0.03125;
}
static double dem_value(uint64_t k, uint64_t c, uint64_t i) {
  return -double(k) * 512.0 - double(c) * 64.0 + double(i % 2048) * 0.0625;
}

static bool same_handler(int sig, void (*before)(int)) {
  struct sigaction now;
  sigaction(sig, nullptr, &now);
  return now.sa_handler == before;
}

int main(int argc, char **argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: fluid_peer RUN NX NY NZ STEPS\n");
    return 2;
  }
  const char *run = argv[1];
  uint64_t counts[3] = {std::strtoull(argv[2], nullptr, 10), std::strtoull(argv[3], nullptr, 10),
                        std::strtoull(argv[4], nullptr, 10)};
  uint64_t steps = std::strtoull(argv[5], nullptr, 10);
  uint64_t n = counts[0] * counts[1] * counts[2];
  std::vector<double> frac(n);
  for (uint64_t i = 0; i < n; ++i) frac[i] = fraction(i);
  double origin[3] = {0.0, 0.0, 0.0};

  // Record signal dispositions, and enable FP traps the way OpenFOAM does.
  const int sigs[] = {SIGINT, SIGTERM, SIGSEGV, SIGBUS, SIGFPE};
  void (*before[5])(int);
  for (int j = 0; j < 5; ++j) {
    struct sigaction sa;
    sigaction(sigs[j], nullptr, &sa);
    before[j] = sa.sa_handler;
  }
  feenableexcept(FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW);
  int traps_before = fegetexcept();

  if (cpl_protocol_version() != 1) {
    std::fprintf(stderr, "cpp fluid: protocol version %u, expected 1\n", cpl_protocol_version());
    return 1;
  }
  cpl_session *s = cpl_fluid_connect(run, origin, 0.01, counts, frac.data(), 0.0, 20.0);
  if (!s) {
    std::fprintf(stderr, "cpp fluid: connect failed: %s\n", cpl_last_error());
    return 1;
  }
  if (cpl_n_cells(s) != n) {
    std::fprintf(stderr, "cpp fluid: n_cells %llu != %llu\n", (unsigned long long)cpl_n_cells(s),
                 (unsigned long long)n);
    return 1;
  }
  for (uint64_t k = 0; k < steps; ++k) {
    double *p = cpl_loan_step(s, k, double(k) * 1e-3, 1e-3);
    if (!p) {
      std::fprintf(stderr, "cpp fluid: loan failed: %s\n", cpl_last_error());
      return 1;
    }
    for (uint64_t c = 0; c < 6; ++c)
      for (uint64_t i = 0; i < n; ++i) p[c * n + i] = fluid_value(k, c, i);
    if (cpl_send_step(s) != 0) {
      std::fprintf(stderr, "cpp fluid: send failed: %s\n", cpl_last_error());
      return 1;
    }
    uint64_t step = 0;
    double t = 0, dt = 0;
    const double *f = nullptr;
    int r = cpl_receive(s, &step, &t, &dt, &f);
    if (r != 1) {
      std::fprintf(stderr, "cpp fluid: receive returned %d: %s\n", r, cpl_last_error());
      return 1;
    }
    if (step != k) {
      std::fprintf(stderr, "cpp fluid: got step %llu want %llu\n", (unsigned long long)step,
                   (unsigned long long)k);
      return 1;
    }
    for (uint64_t c = 0; c < 5; ++c)
      for (uint64_t i = 0; i < n; ++i)
        if (f[c * n + i] != dem_value(k, c, i)) {
          std::fprintf(stderr, "cpp fluid: step %llu comp %llu cell %llu: got %g want %g\n",
                       (unsigned long long)k, (unsigned long long)c, (unsigned long long)i,
                       f[c * n + i], dem_value(k, c, i));
          return 1;
        }
    cpl_release(s);
    std::fprintf(stderr, "cpp fluid: step %llu verified\n", (unsigned long long)k);
  }
  if (cpl_shutdown(s) != 0) {
    std::fprintf(stderr, "cpp fluid: shutdown failed: %s\n", cpl_last_error());
    return 1;
  }
  cpl_close(s);
  for (int j = 0; j < 5; ++j)
    if (!same_handler(sigs[j], before[j])) {
      std::fprintf(stderr, "cpp fluid: the library changed the handler of signal %d\n", sigs[j]);
      return 1;
    }
  if (fegetexcept() != traps_before) {
    std::fprintf(stderr, "cpp fluid: FP trap mask changed from %d to %d\n", traps_before,
                 fegetexcept());
    return 1;
  }
  std::fprintf(stderr, "cpp fluid: done %llu steps, signals and FP environment untouched\n",
               (unsigned long long)steps);
  return 0;
}
