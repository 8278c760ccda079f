#include <dqp/sim/map_io.hpp>

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include <dqp/host/input_file.hpp>
#include <dqp/host/input_error.hpp>

namespace dqp::sim {

namespace {

[[noreturn]] void fail(const std::string& origin, const std::string& what) { throw host::InputError(origin + ": " + what); }

struct Pgm {
  int width = 0;
  int height = 0;
  int maxval = 0;
  std::vector<int> pixels;  // row-major, row 0 first (top of the image)
};

// A P2 pixel takes at least two bytes ("0 "), a 16-bit P5 pixel two: no
// PGM of kMaxPixels pixels is larger than this (with room for comments).
constexpr std::size_t kMaxPgmBytes = 8 * static_cast<std::size_t>(TruthMap::kMaxPixels) + 65536;

Pgm parse_pgm(const std::string& data, const std::string& path) {
  std::size_t pos = 0;
  // Header tokens, skipping white space and '#' comments.
  auto token = [&]() -> std::string {
    for (;;) {
      while (pos < data.size() && std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
      if (pos < data.size() && data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    const std::size_t start = pos;
    while (pos < data.size() && !std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
    return data.substr(start, pos - start);
  };
  auto integer = [&](const char* what) {
    const std::string t = token();
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos || t.size() > 9)
      fail(path, std::string("bad PGM header: ") + what + " '" + t + "'");
    return std::stoi(t);
  };
  const std::string magic = token();
  if (magic != "P5" && magic != "P2") fail(path, "not a PGM image (magic '" + magic.substr(0, 8) + "', expected P5 or P2)");
  Pgm pgm;
  pgm.width = integer("width");
  pgm.height = integer("height");
  pgm.maxval = integer("maxval");
  if (pgm.width <= 0 || pgm.height <= 0) fail(path, "PGM width and height must be positive");
  if (pgm.maxval <= 0 || pgm.maxval > 65535) fail(path, "PGM maxval must be 1..65535");
  check_truth_size(pgm.width, pgm.height, path);
  const std::size_t n = static_cast<std::size_t>(pgm.width) * pgm.height;
  const std::size_t bytes = pgm.maxval > 255 ? 2 : 1;
  // What the header promises must be there before anything is allocated for it.
  if (magic == "P5" && data.size() < pos + 1 + n * bytes) fail(path, "PGM pixel data is truncated (the header promises more)");
  if (magic == "P2" && data.size() - pos < 2 * n - 1) fail(path, "PGM pixel data is truncated (the header promises more)");
  pgm.pixels.resize(n);
  if (magic == "P5") {
    ++pos;  // exactly one white-space byte ends the header
    for (std::size_t i = 0; i < n; ++i) {
      const auto* p = reinterpret_cast<const unsigned char*>(data.data() + pos + i * bytes);
      pgm.pixels[i] = bytes == 2 ? (p[0] << 8 | p[1]) : p[0];
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const std::string t = token();
      if (t.empty()) fail(path, "PGM pixel data is truncated");
      if (t.find_first_not_of("0123456789") != std::string::npos || t.size() > 6) fail(path, "bad PGM pixel value '" + t + "'");
      pgm.pixels[i] = std::stoi(t);
    }
  }
  for (int v : pgm.pixels)
    if (v > pgm.maxval) fail(path, "PGM pixel value above maxval");
  return pgm;
}

template <typename T>
T field(const YAML::Node& doc, const char* key, const std::string& origin) {
  if (!doc[key]) fail(origin, std::string("missing field '") + key + "'");
  try {
    return doc[key].as<T>();
  } catch (const YAML::Exception&) {
    fail(origin, std::string("field '") + key + "' has the wrong type");
  }
}

}  // namespace


RosMapHeader parse_ros_yaml(const std::string& text, const std::string& yaml_path) {
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    fail(yaml_path, std::string("not valid YAML (") + e.msg + ")");
  }
  if (!doc.IsMap()) fail(yaml_path, "top level must be a mapping");
  const auto image = field<std::string>(doc, "image", yaml_path);
  const auto resolution = field<double>(doc, "resolution", yaml_path);
  const auto origin = field<std::vector<double>>(doc, "origin", yaml_path);
  const int negate = doc["negate"] ? field<int>(doc, "negate", yaml_path) : 0;
  const auto occupied_thresh = field<double>(doc, "occupied_thresh", yaml_path);
  const auto free_thresh = field<double>(doc, "free_thresh", yaml_path);
  const std::string mode = doc["mode"] ? field<std::string>(doc, "mode", yaml_path) : "trinary";
  if (image.empty()) fail(yaml_path, "field 'image' is empty");
  if (!kRosResolution.contains(resolution)) fail(yaml_path, "field 'resolution' must be in [0.0001, 1000] m");
  if (origin.size() != 3) fail(yaml_path, "field 'origin' must be [x, y, yaw]");
  if (!kRosOrigin.contains(origin[0]) || !kRosOrigin.contains(origin[1]))
    fail(yaml_path, "field 'origin': x and y must be finite and within 1e7 m");
  // Written so that NaN fails too.
  if (!(std::fabs(origin[2]) <= 1e-9)) fail(yaml_path, "field 'origin': yaw must be 0 (a rotated map is not supported)");
  if (negate != 0 && negate != 1) fail(yaml_path, "field 'negate' must be 0 or 1");
  if (!(occupied_thresh >= 0 && occupied_thresh <= 1)) fail(yaml_path, "field 'occupied_thresh' must be in [0, 1]");
  if (!(free_thresh >= 0 && free_thresh <= occupied_thresh)) fail(yaml_path, "field 'free_thresh' must be in [0, occupied_thresh]");
  if (mode != "trinary" && mode != "scale" && mode != "raw") fail(yaml_path, "field 'mode' must be trinary, scale or raw");
  std::filesystem::path image_path;
  try {
    image_path = image;
    if (image_path.is_relative()) image_path = std::filesystem::path(yaml_path).parent_path() / image_path;
  } catch (const std::exception& e) {
    fail(yaml_path, std::string("field 'image': not a usable path (") + e.what() + ")");
  }
  return {image_path.string(), resolution, origin[0], origin[1], negate == 1, occupied_thresh, free_thresh, mode};
}

TruthMap ros_truth(const RosMapHeader& h, const std::string& pgm_bytes) {
  const Pgm pgm = parse_pgm(pgm_bytes, h.image);
  TruthMap truth(pgm.width, pgm.height, h.resolution, h.origin_x, h.origin_y);
  for (int row = 0; row < pgm.height; ++row) {
    for (int col = 0; col < pgm.width; ++col) {
      const int v = pgm.pixels[static_cast<std::size_t>(row) * pgm.width + col];
      double occ;
      if (h.mode == "raw") {
        occ = v / 100.0;  // raw: the pixel value is the occupancy in percent
      } else {
        const double shade = static_cast<double>(v) / pgm.maxval;
        occ = h.negate ? shade : 1.0 - shade;  // map_server: dark is occupied unless negated
      }
      const Truth t = occ > h.occupied_thresh ? Truth::kOccupied : (occ < h.free_thresh ? Truth::kFree : Truth::kUnknown);
      truth.set(col, pgm.height - 1 - row, t);
    }
  }
  return truth;
}

TruthMap load_ros_map(const std::string& yaml_path) {
  const RosMapHeader h = parse_ros_yaml(host::read_input_file(yaml_path, kMaxTextFileBytes), yaml_path);
  return ros_truth(h, host::read_input_file(h.image, kMaxPgmBytes));
}

void write_ros_map(const TruthMap& truth, const std::string& yaml_path) {
  const std::filesystem::path yaml(yaml_path);
  std::filesystem::path pgm = yaml;
  pgm.replace_extension(".pgm");
  std::ofstream image(pgm, std::ios::binary);
  image << "P5\n" << truth.width() << " " << truth.height() << "\n255\n";
  std::vector<char> row(static_cast<std::size_t>(truth.width()));
  for (int py = truth.height() - 1; py >= 0; --py) {
    for (int px = 0; px < truth.width(); ++px) {
      const Truth t = truth.at(px, py);
      row[static_cast<std::size_t>(px)] = static_cast<char>(t == Truth::kOccupied ? 0 : t == Truth::kFree ? 254 : 205);
    }
    image.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  image.close();
  std::ofstream header(yaml);
  header.precision(15);
  header << "image: " << pgm.filename().string() << "\nresolution: " << truth.resolution() << "\norigin: ["
         << truth.origin_x() << ", " << truth.origin_y() << ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  header.close();
  if (!image || !header) throw host::InputError("--truth-map " + yaml_path + ": cannot write it (or " + pgm.string() + ")");
}

TruthMap load_movingai_map(const std::string& path) { return parse_movingai(host::read_input_file(path, kMaxTextFileBytes), path); }

TruthMap parse_movingai(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string word;
  int width = -1, height = -1;
  bool saw_type = false;
  while (in >> word && word != "map") {
    if (word == "type") {
      if (!(in >> word)) fail(path, "missing the map type after 'type'");
      saw_type = true;
    } else if (word == "height" || word == "width") {
      int v = -1;
      if (!(in >> v) || v <= 0 || v > 4096) fail(path, "bad '" + word + "' line (expected 1..4096)");
      (word == "height" ? height : width) = v;
    } else {
      fail(path, "unexpected header word '" + word.substr(0, 20) + "'");
    }
  }
  if (!saw_type) fail(path, "missing 'type' line (not a MovingAI map?)");
  if (width < 0 || height < 0) fail(path, "missing 'width' or 'height' line");
  if (word != "map") fail(path, "missing 'map' line");
  std::string line;
  std::getline(in, line);  // rest of the "map" line
  // The rows the header promises must be in the file before they are allocated.
  const auto left = text.size() - static_cast<std::size_t>(std::max<std::streamoff>(0, in.tellg()));
  if (left < static_cast<std::size_t>(width) * height)
    fail(path, "header says " + std::to_string(width) + " x " + std::to_string(height) + " but only " + std::to_string(left) +
                   " bytes of rows follow");
  TruthMap truth(width, height, 1.0, 0.0, 0.0);
  for (int row = 0; row < height; ++row) {
    if (!std::getline(in, line)) fail(path, "has " + std::to_string(row) + " map rows, header says " + std::to_string(height));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (static_cast<int>(line.size()) != width)
      fail(path, "map row " + std::to_string(row) + " has " + std::to_string(line.size()) + " characters, header says " +
                     std::to_string(width));
    for (int col = 0; col < width; ++col) {
      const char c = line[col];
      const bool passable = c == '.' || c == 'G' || c == 'S';
      truth.set(col, height - 1 - row, passable ? Truth::kFree : Truth::kOccupied);
    }
  }
  return truth;
}

}  // namespace dqp::sim
