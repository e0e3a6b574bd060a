// Asylum Research force curves: an Igor binary wave, version 5 (Igor
// Technical Note 003): a 64-byte BinHeader5, a 320-byte WaveHeader5, the
// data (rows = points, columns = channels, column-major), then the formula,
// the note (the instrument's "Key: value" lines, separated by CR), the data
// and dimension units and the dimension labels (32 bytes each; the column
// labels Raw, Defl, ZSnsr name the channels). Either byte order; the header's
// 16-bit words sum to zero in the file's order.
//
// Asylum writes heights as the piezo's extension (towards the sample) and
// the deflection in metres: the heights are negated, the signal is Defl /
// InvOLS and the force Defl x SpringConstant (as afmformats reads them).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>

#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

constexpr std::size_t kBinHeader = 64, kWaveHeader = 320, kLabelBytes = 32;

class Bytes {
 public:
  Bytes(const std::string& path, const std::string& data, bool little) : path_(path), data_(data), little_(little) {}

  std::uint64_t unsigned_at(std::size_t offset, std::size_t width, const char* what) const {
    need(offset, width, what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < width; ++i) {
      const std::size_t k = little_ ? width - 1 - i : i;
      v = (v << 8) | static_cast<unsigned char>(data_[offset + k]);
    }
    return v;
  }
  std::int64_t int32_at(std::size_t offset, const char* what) const {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(unsigned_at(offset, 4, what)));
  }
  double float_at(std::size_t offset, std::size_t width, const char* what) const {
    const std::uint64_t bits = unsigned_at(offset, width, what);
    if (width == 4) {
      float f;
      const auto b = static_cast<std::uint32_t>(bits);
      std::memcpy(&f, &b, 4);
      return f;
    }
    double d;
    std::memcpy(&d, &bits, 8);
    return d;
  }
  void need(std::size_t offset, std::size_t width, const char* what) const {
    if (offset > data_.size() || width > data_.size() - offset)
      fail("byte " + std::to_string(offset), std::string("the file ends inside ") + what + " (it is " +
                                                 std::to_string(data_.size()) + " bytes long)");
  }
  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw InputError(path_, where, problem);
  }
  const std::string& data() const { return data_; }

 private:
  const std::string& path_;
  const std::string& data_;
  bool little_;
};

// A size field of the header: non-negative.
std::size_t size_field(const Bytes& b, std::size_t offset, const char* name) {
  const std::int64_t v = b.int32_at(offset, "the header");
  if (v < 0) b.fail("header field " + std::string(name), "negative size " + std::to_string(v));
  return static_cast<std::size_t>(v);
}

struct DataType {
  std::size_t width;
  bool is_float, is_signed;
};

DataType data_type(const Bytes& b, std::int64_t type) {
  if (type & 1) b.fail("header field type", "complex data are not force curves");
  switch (type) {
    case 2: return {4, true, true};
    case 4: return {8, true, true};
    case 8: return {1, false, true};
    case 0x10: return {2, false, true};
    case 0x20: return {4, false, true};
    case 0x48: return {1, false, false};
    case 0x50: return {2, false, false};
    case 0x60: return {4, false, false};
    default: b.fail("header field type", "unknown data type " + std::to_string(type) + " (text waves are not read)");
  }
}

double value_at(const Bytes& b, std::size_t offset, const DataType& t) {
  if (t.is_float) return b.float_at(offset, t.width, "the data");
  const std::uint64_t u = b.unsigned_at(offset, t.width, "the data");
  if (!t.is_signed) return static_cast<double>(u);
  const std::uint64_t sign = std::uint64_t{1} << (8 * t.width - 1);
  return static_cast<double>(static_cast<std::int64_t>(u ^ sign) - static_cast<std::int64_t>(sign));
}

std::map<std::string, std::string> note_values(const std::string& note) {
  std::map<std::string, std::string> out;
  std::size_t start = 0;
  while (start < note.size()) {
    std::size_t end = note.find_first_of("\r\n", start);
    if (end == std::string::npos) end = note.size();
    const std::string line = note.substr(start, end - start);
    start = end + 1;
    const auto colon = line.find(':');
    if (colon == std::string::npos || colon == 0) continue;
    std::string value = line.substr(colon + 1);
    const auto first = value.find_first_not_of(" \t");
    value = first == std::string::npos ? "" : value.substr(first, value.find_last_not_of(" \t") - first + 1);
    out.emplace(line.substr(0, colon), value);
  }
  return out;
}

std::optional<double> note_number(const Bytes& b, const std::map<std::string, std::string>& note, const std::string& key) {
  const auto it = note.find(key);
  if (it == note.end()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || !std::isfinite(v)) b.fail("note, key " + key, "expected a number");
  return v;
}

// ASCII only: the note is in the instrument's 8-bit code page.
std::string ascii(const std::string& s) {
  std::string out;
  for (char c : s) out += static_cast<unsigned char>(c) < 0x80 && static_cast<unsigned char>(c) >= 0x20 ? c : '?';
  return out;
}

}  // namespace

std::vector<InstrumentCurve> read_igor_ibw(const std::string& path, const std::string& data) {
  if (data.size() < 2) throw InputError(path, "", "too short for an Igor binary wave (" + std::to_string(data.size()) + " bytes)");
  const auto b0 = static_cast<unsigned char>(data[0]), b1 = static_cast<unsigned char>(data[1]);
  const bool little = b1 == 0 && b0 != 0;
  const Bytes b(path, data, little);
  const std::uint64_t version = b.unsigned_at(0, 2, "the header");
  if (version != 5)
    b.fail("header field version", "version " + std::to_string(b0 | (b1 << 8)) + " (little-endian) or " +
                                       std::to_string((b0 << 8) | b1) + " (big-endian); only Igor binary wave version 5 is read");
  b.need(0, kBinHeader + kWaveHeader, "the header");
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < kBinHeader + kWaveHeader; i += 2) sum += static_cast<std::uint32_t>(b.unsigned_at(i, 2, "the header"));
  if ((sum & 0xFFFF) != 0)
    b.fail("header field checksum", std::string("the header's checksum fails when read ") +
                                        (little ? "little" : "big") + "-endian: wrong byte order or a corrupt header");

  const std::size_t wfm_size = size_field(b, 4, "wfmSize");
  const std::size_t formula_size = size_field(b, 8, "formulaSize");
  const std::size_t note_size = size_field(b, 12, "noteSize");
  const std::size_t data_units_size = size_field(b, 16, "dataEUnitsSize");
  std::size_t dim_units_size = 0, dim_labels[4];
  for (std::size_t d = 0; d < 4; ++d) dim_units_size += size_field(b, 20 + 4 * d, "dimEUnitsSize");
  for (std::size_t d = 0; d < 4; ++d) dim_labels[d] = size_field(b, 36 + 4 * d, "dimLabelsSize");

  const std::size_t wave = kBinHeader;
  const DataType type = data_type(b, static_cast<std::int64_t>(b.unsigned_at(wave + 16, 2, "the header")));
  const std::int64_t npnts = b.int32_at(wave + 12, "the header");
  std::int64_t dims[4];
  for (std::size_t d = 0; d < 4; ++d) dims[d] = b.int32_at(wave + 68 + 4 * d, "the header");
  const std::int64_t rows = dims[0], cols = dims[1] == 0 ? 1 : dims[1];
  if (rows <= 0 || cols <= 0 || dims[2] > 1 || dims[3] > 1 || rows * cols != npnts)
    b.fail("header field nDim", "expected a table of points x channels whose size is npnts = " + std::to_string(npnts));
  const std::size_t data_bytes = static_cast<std::size_t>(npnts) * type.width;
  if (wfm_size < kWaveHeader || wfm_size - kWaveHeader < data_bytes)
    b.fail("header field wfmSize", "the wave's size " + std::to_string(wfm_size) + " bytes is less than its " +
                                       std::to_string(npnts) + " points need");
  const std::size_t data_at = kBinHeader + kWaveHeader;
  b.need(data_at, data_bytes, "the data");
  std::size_t at = kBinHeader + wfm_size + formula_size;
  b.need(at, note_size, "the note");
  const auto note = note_values(data.substr(at, note_size));
  at += note_size + data_units_size + dim_units_size + dim_labels[0];
  b.need(at, dim_labels[1], "the column labels");
  std::vector<std::string> labels;
  for (std::size_t k = kLabelBytes; k + kLabelBytes <= dim_labels[1]; k += kLabelBytes) {
    const std::string raw = data.substr(at + k, kLabelBytes);
    labels.push_back(raw.substr(0, raw.find('\0')));
  }
  const auto column = [&](std::initializer_list<const char*> names) -> std::optional<std::size_t> {
    for (const char* name : names)
      for (std::size_t c = 0; c < labels.size() && c < static_cast<std::size_t>(cols); ++c)
        if (labels[c] == name) return c;
    return std::nullopt;
  };
  const auto read_column = [&](std::size_t c, double factor) {
    std::vector<double> out(static_cast<std::size_t>(rows));
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i] = factor * value_at(b, data_at + (c * static_cast<std::size_t>(rows) + i) * type.width, type);
    return out;
  };

  InstrumentCurve curve;
  curve.file = path;
  curve.format = "Asylum Research Igor binary wave (.ibw)";
  const auto defl = column({"Defl", "Deflection"});
  if (!defl) b.fail("column labels", "no Defl or Deflection column (labels found: " + ascii([&] {
                                         std::string l;
                                         for (const auto& s : labels) l += (l.empty() ? "" : ", ") + s;
                                         return l.empty() ? std::string("none") : l;
                                       }()) + ")");
  if (const auto raw = column({"Raw", "Height"})) curve.height_piezo_m = read_column(*raw, -1.0);
  if (const auto sensor = column({"ZSnsr", "ZSensor"})) curve.height_measured_m = read_column(*sensor, -1.0);
  curve.file_deflection_m = read_column(*defl, 1.0);
  const auto invols = note_number(b, note, "InvOLS");
  const auto spring = note_number(b, note, "SpringConstant");
  if (invols && *invols > 0) {
    curve.sensitivity_m_V = {invols, "file"};
    curve.signal = curve.file_deflection_m;
    for (double& v : curve.signal) v /= *invols;
  }
  if (spring && *spring > 0) {
    curve.spring_constant_N_m = {spring, "file"};
    curve.file_force_N = curve.file_deflection_m;
    for (double& v : curve.file_force_N) v *= *spring;
  }
  if (const auto rate = note_number(b, note, "NumPtsPerSec"); rate && *rate > 0) {
    curve.time_s.resize(static_cast<std::size_t>(rows));
    for (std::size_t i = 0; i < curve.time_s.size(); ++i) curve.time_s[i] = static_cast<double>(i) / *rate;
  }
  for (const char* key : {"Date", "Time", "MicroscopeModel", "Version", "ImagingMode", "TriggerChannel", "TriggerPoint"}) {
    const auto it = note.find(key);
    if (it != note.end()) curve.metadata.emplace_back(key, ascii(key == std::string("Time") ? time_24h(it->second) : it->second));
  }
  // Extend up to the piezo's lowest point (the heights' minimum), then retract.
  const std::vector<double>& h = curve.height_piezo_m.empty() ? curve.height_measured_m : curve.height_piezo_m;
  std::size_t turn = h.empty() ? curve.file_deflection_m.size() - 1 : 0;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i] < h[turn]) turn = i;
  InstrumentSegment extend{"extend", 0, turn + 1, {}, note_number(b, note, "ApproachVelocity")};
  add_segment(curve, extend);
  if (turn + 1 < curve.file_deflection_m.size()) {
    InstrumentSegment retract{"retract", 0, curve.file_deflection_m.size() - turn - 1, {}, note_number(b, note, "RetractVelocity")};
    add_segment(curve, retract);
  }
  if (!curve.time_s.empty())
    for (auto& s : curve.segments) s.duration_s = static_cast<double>(s.end - s.begin) * (curve.time_s.size() > 1 ? curve.time_s[1] : 0.0);
  return {curve};
}

}  // namespace sootfit::io::instrument
