// libFuzzer target: the map loaders on hostile files. The first byte picks
// the format (ROS map_server YAML + PGM, MovingAI, JSON world), the rest is
// the file (for ROS: two bytes of YAML length, the YAML, then the PGM); a
// loaded map is then turned into a planning grid at a resolution the input
// picks. Bad input must end in InputError; any other exception, crash,
// sanitizer report or a map over its limits is a finding.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>

#include <dqp/map/grid_map.hpp>
#include <dqp/host/input_error.hpp>
#include "fuzz_input.hpp"
#include <dqp/sim/map_io.hpp>
#include <dqp/sim/world.hpp>

namespace {

using namespace dqp;
using namespace dqp::sim;

void check(const TruthMap& truth) {
  if (truth.width() < 1 || truth.height() < 1 ||
      static_cast<long long>(truth.width()) * truth.height() > TruthMap::kMaxPixels)
    fuzz::broken("fuzz_maps", "a map outside the raster limits was accepted");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto grid = std::make_unique<GridMap>();
  fuzz::Input in(data, size);
  const std::uint8_t format = in.byte() % 3;
  constexpr double kResolutions[] = {0.25, 0.5, 1.0, 2.0, 0.01, 100.0};
  const double resolution = in.pick(kResolutions);
  try {
    TruthMap truth;
    if (format == 0) {
      const std::size_t yaml_len = std::min<std::size_t>(in.raw<std::uint16_t>(), in.left());
      const std::size_t at = size - in.left();
      const std::string yaml(reinterpret_cast<const char*>(data + at), yaml_len);
      const std::string pgm(reinterpret_cast<const char*>(data + at + yaml_len), size - at - yaml_len);
      const RosMapHeader h = parse_ros_yaml(yaml, "fuzz.yaml");
      truth = ros_truth(h, pgm);
    } else {
      const std::size_t at = size - in.left();
      const std::string text(reinterpret_cast<const char*>(data + at), size - at);
      if (format == 1) {
        truth = parse_movingai(text, "fuzz.map");
      } else {
        truth = rasterise(parse_world_json(text, "fuzz.json"), 0.1, "fuzz.json");
      }
    }
    check(truth);
    truth.to_grid(resolution, SafetyParams{}, *grid);
    if (!grid->layers_current()) fuzz::broken("fuzz_maps", "a grid without current layers");
  } catch (const host::InputError&) {
    // refused with a reason: the contract
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_maps: an exception other than host::InputError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
