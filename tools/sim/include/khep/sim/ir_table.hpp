// `khep-sim --ir-table`: the IR proximity model against the published
// white-wall table (khepera2-hardware.md section 3, the rnr-sdk column),
// printed from the simulator's own code so the figures quoted in notes
// come from the model that runs.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace khep::sim {

// Print, for every point of the default curve (world::DefaultIrCurve()) a
// reading can show (8 .. 100 mm), a front sensor facing a flat white wall:
// the curve's value; the noiseless model of a nominal sensor (gain 1,
// floor 80); the mean and standard deviation of a
// nominal sensor's readings with the default per-reading noise; and the
// mean and standard deviation over `robots` simulated robots, each with
// its own drawn gain and floor (the default per-sensor spread) and noise.
// Seeds are seed, seed + 1, ...; the output is a function of them.
// robot_path: a robot file (khep/world/world_io.hpp, LoadRobotFile) whose
// IR model, curve and spread are printed instead of the defaults ("" =
// the defaults); a bad file throws world::WorldError.
void PrintIrTable(std::ostream& out, uint64_t seed, int robots = 1000,
                  const std::string& robot_path = "");

}  // namespace khep::sim
