#include "map_io.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "error.hpp"

namespace dqp::sim {

namespace {

[[noreturn]] void fail(const std::string& origin, const std::string& what) { throw InputError(origin + ": " + what); }

struct Pgm {
  int width = 0;
  int height = 0;
  int maxval = 0;
  std::vector<int> pixels;  // row-major, row 0 first (top of the image)
};

Pgm read_pgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open image");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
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
  if (static_cast<long long>(pgm.width) * pgm.height > 100'000'000LL) fail(path, "PGM image is larger than 100 Mpixel");
  const std::size_t n = static_cast<std::size_t>(pgm.width) * pgm.height;
  pgm.pixels.resize(n);
  if (magic == "P5") {
    ++pos;  // exactly one white-space byte ends the header
    const std::size_t bytes = pgm.maxval > 255 ? 2 : 1;
    if (data.size() < pos + n * bytes) fail(path, "PGM pixel data is truncated");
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

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TruthMap load_ros_map(const std::string& yaml_path) {
  YAML::Node doc;
  try {
    doc = YAML::Load(read_text_file(yaml_path));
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
  if (!(resolution > 0) || !std::isfinite(resolution)) fail(yaml_path, "field 'resolution' must be positive");
  if (origin.size() != 3 || !std::isfinite(origin[0]) || !std::isfinite(origin[1]))
    fail(yaml_path, "field 'origin' must be [x, y, yaw]");
  if (std::fabs(origin[2]) > 1e-9) fail(yaml_path, "field 'origin': a rotated map (yaw != 0) is not supported");
  if (negate != 0 && negate != 1) fail(yaml_path, "field 'negate' must be 0 or 1");
  if (!(occupied_thresh >= 0 && occupied_thresh <= 1)) fail(yaml_path, "field 'occupied_thresh' must be in [0, 1]");
  if (!(free_thresh >= 0 && free_thresh <= occupied_thresh)) fail(yaml_path, "field 'free_thresh' must be in [0, occupied_thresh]");
  if (mode != "trinary" && mode != "scale" && mode != "raw") fail(yaml_path, "field 'mode' must be trinary, scale or raw");

  std::filesystem::path image_path(image);
  if (image_path.is_relative()) image_path = std::filesystem::path(yaml_path).parent_path() / image_path;
  const Pgm pgm = read_pgm(image_path.string());
  TruthMap truth(pgm.width, pgm.height, resolution, origin[0], origin[1]);
  for (int row = 0; row < pgm.height; ++row) {
    for (int col = 0; col < pgm.width; ++col) {
      const int v = pgm.pixels[static_cast<std::size_t>(row) * pgm.width + col];
      double occ;
      if (mode == "raw") {
        occ = v / 100.0;  // raw: the pixel value is the occupancy in percent
      } else {
        const double shade = static_cast<double>(v) / pgm.maxval;
        occ = negate ? shade : 1.0 - shade;  // map_server: dark is occupied unless negated
      }
      const Truth t = occ > occupied_thresh ? Truth::kOccupied : (occ < free_thresh ? Truth::kFree : Truth::kUnknown);
      truth.set(col, pgm.height - 1 - row, t);
    }
  }
  return truth;
}

TruthMap load_movingai_map(const std::string& path) {
  std::istringstream in(read_text_file(path));
  std::string word;
  int width = -1, height = -1;
  bool saw_type = false;
  while (in >> word && word != "map") {
    if (word == "type") {
      in >> word;
      saw_type = true;
    } else if (word == "height" || word == "width") {
      int v = -1;
      if (!(in >> v) || v <= 0 || v > 100000) fail(path, "bad '" + word + "' line");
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
