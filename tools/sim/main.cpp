// khep-sim: a simulated Khepera II on a pseudo-terminal (tools/sim/README.md;
// time model in khep/sim/runner.hpp). All the work is in khep::sim_app.
#include <iostream>
#include <new>

#include "khep/mapping/map_io.hpp"
#include "khep/sim/ir_table.hpp"
#include "khep/sim/runner.hpp"
#include "khep/world/world_io.hpp"
#include "khep/world/world_json.hpp"

namespace {

// --print-world / --print-map: the file as this loader reads it, as JSON.
int PrintResolved(const khep::sim::Options& o) {
  if (!o.print_map.empty()) {
    const khep::mapping::MapImage m = khep::mapping::LoadMapYaml(o.print_map);
    khep::world::WriteMapJson(std::cout, m, o.print_map);
    std::cout << "\n";
  } else {
    khep::world::World w = khep::world::LoadWorld(o.world_path);
    if (!o.robot_path.empty()) khep::world::LoadRobotFile(o.robot_path, &w);
    khep::world::WriteWorldJson(std::cout, w);
  }
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "khep-sim: cannot write the JSON to stdout\n";
    return 1;
  }
  return 0;
}

int SimMain(int argc, char** argv) {
  khep::sim::Options o;
  if (auto code = khep::sim::ParseOptions(argc, argv, &o, std::cout, std::cerr)) return *code;
  if (o.ir_table) {
    khep::sim::PrintIrTable(std::cout, o.seed.value_or(1), o.ir_table_robots, o.robot_path);
    return 0;
  }
  if (o.print_world || !o.print_map.empty()) return PrintResolved(o);
  return khep::sim::RunSim(o, std::cerr);
}

}  // namespace

// Exit codes (--help): 0 done, 1 run-time failure, 2 bad option or world.
// Whatever RunSim does not report itself ends here, named.
int main(int argc, char** argv) {
  try {
    return SimMain(argc, argv);
  } catch (const khep::world::WorldError& e) {
    std::cerr << "khep-sim: " << e.what() << "\n";
    return 2;
  } catch (const khep::mapping::MapError& e) {
    std::cerr << "khep-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "khep-sim: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "khep-sim: failed: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "khep-sim: failed: an unknown exception\n";
    return 1;
  }
}
