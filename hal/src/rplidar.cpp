#include <dqp/hal/rplidar.hpp>
#include <dqp/hal/rplidar_sensor.hpp>

#include <algorithm>
#include <cmath>

namespace dqp::hal::rplidar {

namespace {
constexpr std::uint8_t kSync = 0xA5;
constexpr std::uint8_t kSync2 = 0x5A;
constexpr double kPi = 3.14159265358979323846;
}  // namespace

int encode_request(Command command, const std::uint8_t* payload, int n, std::uint8_t* out, int capacity) {
  const int size = n > 0 ? 3 + n + 1 : 2;
  if (n < 0 || n > 255 || capacity < size) return 0;
  out[0] = kSync;
  out[1] = static_cast<std::uint8_t>(command);
  if (n == 0) return size;
  out[2] = static_cast<std::uint8_t>(n);
  std::uint8_t checksum = 0;
  for (int i = 0; i < n; ++i) out[3 + i] = payload[i];
  for (int i = 0; i < 3 + n; ++i) checksum ^= out[i];
  out[3 + n] = checksum;
  return size;
}

void encode_descriptor(const Descriptor& d, std::uint8_t out[7]) {
  const std::uint32_t word = (d.length & 0x3FFFFFFFu) | (static_cast<std::uint32_t>(d.mode) << 30);
  out[0] = kSync;
  out[1] = kSync2;
  for (int i = 0; i < 4; ++i) out[2 + i] = static_cast<std::uint8_t>(word >> (8 * i));
  out[6] = d.type;
}

void encode_sample(const Sample& s, std::uint8_t out[5]) {
  const auto angle_q6 = static_cast<std::uint16_t>(std::clamp(std::lround(s.angle_deg * 64.0), 0L, 360L * 64 - 1));
  const auto distance_q2 = static_cast<std::uint16_t>(std::clamp(std::lround(s.distance_m * 4000.0), 0L, 65535L));
  out[0] = static_cast<std::uint8_t>((std::min<int>(s.quality, 63) << 2) | (s.start ? 0x1 : 0x2));
  out[1] = static_cast<std::uint8_t>(((angle_q6 & 0x7F) << 1) | 0x1);
  out[2] = static_cast<std::uint8_t>(angle_q6 >> 7);
  out[3] = static_cast<std::uint8_t>(distance_q2 & 0xFF);
  out[4] = static_cast<std::uint8_t>(distance_q2 >> 8);
}

void Decoder::expect(const Descriptor& d) {
  wanted_ = d;
  state_ = State::kDescriptor;
  have_ = 0;
}

Decoder::Event Decoder::feed(std::uint8_t byte) {
  switch (state_) {
    case State::kIdle:
      ++discarded_;
      return Event::kNone;
    case State::kDescriptor: {
      // The two sync bytes, then the rest; a mismatch drops what was held
      // (counted) and the byte may begin the next try.
      buf_[have_++] = byte;
      const bool sync_ok = (have_ < 1 || buf_[0] == kSync) && (have_ < 2 || buf_[1] == kSync2);
      if (!sync_ok) {
        const bool restart = byte == kSync;
        discarded_ += static_cast<std::uint32_t>(restart ? have_ - 1 : have_);
        have_ = 0;
        if (restart) buf_[have_++] = byte;
        return Event::kNone;
      }
      if (have_ < 7) return Event::kNone;
      std::uint8_t expected[7];
      encode_descriptor(wanted_, expected);
      if (!std::equal(buf_, buf_ + 7, expected)) {
        discarded_ += 7;  // another response than the one asked for
        have_ = 0;
        return Event::kNone;
      }
      have_ = 0;
      state_ = wanted_.mode == 1 ? State::kSamples : State::kPayload;
      return Event::kNone;
    }
    case State::kPayload:
      buf_[have_++] = byte;
      if (have_ < static_cast<int>(wanted_.length)) return Event::kNone;
      return finish_payload();
    case State::kSamples:
      buf_[have_++] = byte;
      if (have_ < 5) return Event::kNone;
      return take_sample_window();
  }
  return Event::kNone;
}

Decoder::Event Decoder::finish_payload() {
  state_ = State::kIdle;
  have_ = 0;
  if (wanted_.type == kHealthDescriptor.type) {
    health_.status = buf_[0];
    health_.error_code = static_cast<std::uint16_t>(buf_[1] | (buf_[2] << 8));
    return Event::kHealth;
  }
  info_.model = buf_[0];
  info_.firmware_minor = buf_[1];
  info_.firmware_major = buf_[2];
  info_.hardware = buf_[3];
  std::copy(buf_ + 4, buf_ + 20, info_.serial);
  return Event::kInfo;
}

Decoder::Event Decoder::take_sample_window() {
  const bool start = buf_[0] & 0x1;
  const bool not_start = buf_[0] & 0x2;
  const bool check = buf_[1] & 0x1;
  const int angle_q6 = (buf_[1] >> 1) | (buf_[2] << 7);
  if (start == not_start || !check || angle_q6 >= 360 * 64) {
    // Not a sample: slide the window by one byte.
    ++bad_samples_;
    ++discarded_;
    std::copy(buf_ + 1, buf_ + 5, buf_);
    have_ = 4;
    return Event::kNone;
  }
  have_ = 0;
  sample_.start = start;
  sample_.quality = static_cast<std::uint8_t>(buf_[0] >> 2);
  sample_.angle_deg = angle_q6 / 64.0;
  sample_.distance_m = (buf_[3] | (buf_[4] << 8)) / 4000.0;
  return Event::kSample;
}

void SweepBuilder::configure(int bins, double range_max_m) {
  bins_ = std::clamp(bins, 8, Scan::kMaxBeams);
  range_max_ = range_max_m;
  any_rotation_ = false;
  begin_rotation();
}

void SweepBuilder::begin_rotation() {
  std::fill(current_, current_ + bins_, 0.0f);
  seen_bins_ = 0;
}

bool SweepBuilder::add(const Sample& s) {
  bool completed = false;
  if (s.start) {
    // A rotation is only as good as the bins it saw: one cut short by a
    // restart or garbage is dropped rather than flown on.
    completed = any_rotation_ && seen_bins_ * 4 >= bins_;
    if (completed) std::copy(current_, current_ + bins_, done_);
    any_rotation_ = true;
    begin_rotation();
  }
  if (!any_rotation_ || s.distance_m <= 0.0) return completed;
  // Clockwise on the device, counter-clockwise in the scan.
  const double ccw = std::fmod(360.0 - s.angle_deg, 360.0) * kPi / 180.0;
  const int bin = static_cast<int>(std::lround(ccw / (2.0 * kPi) * bins_)) % bins_;
  float& r = current_[bin];
  if (r <= 0.0f) ++seen_bins_;
  const auto d = static_cast<float>(std::min(s.distance_m, range_max_));
  if (r <= 0.0f || d < r) r = d;
  return completed;
}

void SweepBuilder::take(Scan& scan) const { fill_full_circle(scan, done_, bins_, range_max_); }

}  // namespace dqp::hal::rplidar
