// khepd's exploration for mapping (`--task explore`, control/explorer.hpp),
// from the config file's `explore:` section:
//
//   explore:
//     walls_first: true          # follow the first wall found before any
//                                # frontier (walls are what the IR maps)
//     follow_new_walls: true     # a wall met where no follow has been is
//                                # followed before the next frontier
//     wall_follow_max_mm: 8000   # one follow's budget (encoder travel)
//     revisit_end_mm: 120        # a follow ends after this much driving on
//                                # walls followed before (loop closed)
//     cruise_mm_s: 100           # top speed on routes to frontiers
//     cell_mm: 10                # the exploration grid's cells: the
//                                # occupancy grid downsampled, rounded to
//                                # whole navigation.map_resolution_mm cells
//     unknown_cost: 8            # routes through unknown cells cost this
//                                # much more per length, in 1/16ths (8: 1.5x;
//                                # 253 at most; unknown is never a wall)
//     replan_period_ms: 1000     # the grid is re-read this often
//     leg_timeout_ms: 30000      # a frontier not reached by then is blacklisted
//     max_time_s: 0              # end after this much robot time (0: none)
//     loop_close_above_mm: 50    # joint uncertainty (the SLAM's) above this:
//                                # back to a well-mapped stretch...
//     loop_close_below_mm: 25    # ...until it is below this
//     loop_follow_mm: 300        # wall followed there
//     anchor_spacing_mm: 150     # well-mapped places kept along the walls
//
// Errors name the file and the field (ConfigError).
#ifndef KHEP_HOST_APP_EXPLORE_CONFIG_HPP_
#define KHEP_HOST_APP_EXPLORE_CONFIG_HPP_

#include <string>

#include "khep/control/explorer.hpp"

namespace YAML {
class Node;
}

namespace khep::app {

struct ExploreConfig {
  control::ExplorerParams params;
};

// Applies an `explore:` node of the config file `file` onto *e.
void ApplyExplore(const YAML::Node& n, const std::string& file, ExploreConfig* e);
// The section as the stored config (config.yaml) writes it.
std::string ExploreYaml(const ExploreConfig& e);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_EXPLORE_CONFIG_HPP_
