// khep-sim: a simulated Khepera II on a pseudo-terminal (tools/sim/README.md;
// time model in khep/sim/runner.hpp). All the work is in khep::sim_app.
#include <iostream>

#include "khep/sim/ir_table.hpp"
#include "khep/sim/runner.hpp"

int main(int argc, char** argv) {
  khep::sim::Options o;
  if (auto code = khep::sim::ParseOptions(argc, argv, &o, std::cout, std::cerr)) return *code;
  if (o.ir_table) {
    khep::sim::PrintIrTable(std::cout, o.seed.value_or(1), o.ir_table_robots);
    return 0;
  }
  return khep::sim::RunSim(o, std::cerr);
}
