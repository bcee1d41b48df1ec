#include <cstdio>

#include "app/commands.hpp"
#include "io/map_files.hpp"
#include "io/map_score.hpp"

namespace travd::app {

int run_score(const ScoreOptions& options) {
  const MapRaster estimate = read_map(options.estimate_yaml);
  const MapRaster truth = read_map(options.truth_yaml);
  const MapScore score = score_map(estimate, truth);
  std::printf("score: %s\n", format_score(score).c_str());
  bool ok = true;
  if (options.max_wrong_pct && score.wrong_pct() > *options.max_wrong_pct) {
    std::fprintf(stderr, "score: %.2f %% wrong exceeds the limit of %.2f %%\n", score.wrong_pct(),
                 *options.max_wrong_pct);
    ok = false;
  }
  if (options.max_false_traversable_pct && score.false_traversable_pct() > *options.max_false_traversable_pct) {
    std::fprintf(stderr, "score: %.2f %% false-traversable (of all cells) exceeds the limit of %.2f %%\n",
                 score.false_traversable_pct(), *options.max_false_traversable_pct);
    ok = false;
  }
  if (options.max_false_traversable_of_obstacles_pct &&
      score.false_traversable_of_obstacles_pct() > *options.max_false_traversable_of_obstacles_pct) {
    std::fprintf(stderr, "score: %.2f %% of the obstacles called traversable exceeds the limit of %.2f %%\n",
                 score.false_traversable_of_obstacles_pct(), *options.max_false_traversable_of_obstacles_pct);
    ok = false;
  }
  return ok ? 0 : 1;
}

}  // namespace travd::app
