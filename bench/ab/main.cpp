// bench/ab/ab.sh's driver: the benchmark bed on two engines in one process, runs of each
// alternating, so that the machine's drift falls on both alike.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

extern "C" {
void *old_make(const char *, int, int, double);
void old_run(void *, int);
unsigned long old_count(void *);
double old_probe(void *);
void old_free(void *);
void *new_make(const char *, int, int, double);
void new_run(void *, int);
unsigned long new_count(void *);
double new_probe(void *);
void new_free(void *);
}

int main(int argc, char **argv) {
  if (argc < 8 || (argc - 5) % 3 != 0) {
    std::fprintf(stderr, "usage: %s BED.csv STEPS ROUNDS THREADS TX TY ZCUT [TX TY ZCUT ...]\n",
                 argv[0]);
    return 2;
  }
  const char *bed = argv[1];
  const int chunk = std::atoi(argv[2]), rounds = std::atoi(argv[3]);
  omp_set_num_threads(std::atoi(argv[4]));
  for (int a = 5; a + 2 < argc; a += 3) {
    const int tx = std::atoi(argv[a]), ty = std::atoi(argv[a + 1]);
    const double z = std::atof(argv[a + 2]);
    void *sims[2] = {old_make(bed, tx, ty, z), new_make(bed, tx, ty, z)};
    void (*run[2])(void *, int) = {old_run, new_run};
    const double n = double(old_count(sims[0]));
    // At least `chunk` steps and as many particle-steps as the 16k bed in `chunk` steps.
    const int steps = std::max(chunk, int(chunk * 16128.0 / n));
    std::vector<double> ns[2];
    for (int r = 0; r < rounds; ++r)
      for (int m = 0; m < 2; ++m) {
        const auto t0 = std::chrono::steady_clock::now();
        run[m](sims[m], steps);
        const std::chrono::duration<double> dt = std::chrono::steady_clock::now() - t0;
        ns[m].push_back(dt.count() * 1e9 / (n * steps));
      }
    const auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    };
    int faster = 0;
    for (int r = 0; r < rounds; ++r)
      faster += ns[1][r] < ns[0][r];
    std::printf("%7.0f grains, %d threads: old %.1f, new %.1f ns per particle-step (new/old %.3f, "
                "new faster in %d of %d rounds; same trajectory: %s)\n",
                n, omp_get_max_threads(), median(ns[0]), median(ns[1]),
                median(ns[1]) / median(ns[0]), faster, rounds,
                old_probe(sims[0]) == new_probe(sims[1]) ? "yes" : "NO");
    old_free(sims[0]);
    new_free(sims[1]);
  }
  return 0;
}
