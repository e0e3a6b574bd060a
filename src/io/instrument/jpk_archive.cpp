#include "jpk_archive.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "conversion_chain.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {
namespace {

constexpr double kMaxPoints = 1e8;  // per segment: 10 h at 2.5 kHz

// A segment's own key, or the one its force-segment-header-info.*=K points at in the shared data.
std::optional<std::string> segment_value(const Properties& seg, const std::string& key) {
  if (auto v = seg.get("force-segment-header." + key)) return v;
  if (auto info = seg.get("force-segment-header.force-segment-header-info.*"))
    return seg.get("force-segment-header-info." + *info + "." + key);
  return std::nullopt;
}

std::optional<double> segment_number(const Properties& seg, const std::string& key) {
  if (seg.has("force-segment-header." + key)) return seg.number("force-segment-header." + key);
  if (auto info = seg.get("force-segment-header.force-segment-header-info.*"))
    return seg.optional_number("force-segment-header-info." + *info + "." + key);
  return std::nullopt;
}

// extend, retract or pause, from settings.style or the segment's name ("extend-spm").
std::string segment_kind(const Properties& seg, const std::string& file, const std::string& member) {
  std::string style = segment_value(seg, "settings.style").value_or("");
  if (style.empty()) style = segment_value(seg, "name.name").value_or("");
  for (const char* kind : {"extend", "retract", "pause"})
    if (style.rfind(kind, 0) == 0) return kind;
  throw InputError(file, member,
                   "the segment is neither extend, retract nor pause (force-segment-header.settings.style)");
}

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool contains(const std::vector<std::string>& list, const std::string& name) {
  return std::find(list.begin(), list.end(), name) != list.end();
}

struct SegmentReader {
  const JpkCurveSource& source;
  const Properties& seg;
  std::string dir;  // <prefix>segments/N/
  std::size_t points;

  std::string chain_prefix(const std::string& channel) const {
    if (auto lcd = seg.get("channel." + channel + ".lcd-info.*")) return "lcd-info." + *lcd + ".";
    return "channel." + channel + ".";
  }

  // The channel converted to `slot` ("" = its default slot).
  std::vector<double> channel(const std::string& name, const std::string& slot = "") const {
    const ConversionChain chain(seg, chain_prefix(name));
    const std::string member = dir + seg.text("channel." + name + ".data.file.name");
    const std::string data = source.archive.read(member);
    const std::size_t width = chain.raw_bytes();
    if (data.size() / width < points)
      throw InputError(source.archive.path(), member,
                       "the channel holds " + std::to_string(data.size()) + " bytes (" +
                           std::to_string(data.size() / width) + " values of " + std::to_string(width) +
                           " bytes) but the segment header says " + std::to_string(points) +
                           " points (force-segment-header.num-points)");
    return chain.convert(data, points, slot.empty() ? chain.default_slot() : slot);
  }

  ConversionChain deflection_chain() const { return ConversionChain(seg, chain_prefix("vDeflection")); }
};

}  // namespace

Properties shared_properties(const ZipArchive& archive) {
  const std::string member = "shared-data/header.properties";
  if (!archive.has(member)) return {};
  return Properties(archive.read(member), archive.path(), member);
}

InstrumentCurve read_jpk_curve(const JpkCurveSource& source) {
  InstrumentCurve curve;
  curve.file = source.archive.path();
  curve.format = source.format;
  curve.index = source.index;
  CurveColumns columns;
  auto& [piezo, measured, signal, deflection, force, time] = columns;
  double t0 = 0.0;
  for (std::size_t n = 0;; ++n) {
    const std::string dir = source.prefix + "segments/" + std::to_string(n) + "/";
    const std::string member = dir + "segment-header.properties";
    if (!source.archive.has(member)) break;
    Properties seg(source.archive.read(member), source.archive.path(), member);
    seg.merge(source.shared);
    const double count = seg.number("force-segment-header.num-points");
    if (!(count >= 0 && count <= kMaxPoints && count == std::floor(count)))
      seg.fail("force-segment-header.num-points", "expected a whole number of points from 0 to 1e8");
    const SegmentReader reader{source, seg, dir, static_cast<std::size_t>(count)};
    const std::vector<std::string> channels = words(seg.text("channels.list"));
    if (!contains(channels, "vDeflection"))
      seg.fail("channels.list", "no vDeflection channel (the cantilever's deflection)");

    const ConversionChain chain = reader.deflection_chain();
    signal.add(reader.channel("vDeflection", chain.base_slot()));
    deflection.add(chain.defined("distance") ? std::optional(reader.channel("vDeflection", "distance")) : std::nullopt);
    force.add(chain.defined("force") ? std::optional(reader.channel("vDeflection", "force")) : std::nullopt);
    if (!curve.sensitivity_m_V.value)
      if (const auto d = chain.step("distance"); d && d->from == chain.base_slot() && d->offset == 0.0)
        curve.sensitivity_m_V = {d->multiplier, "file"};
    if (!curve.spring_constant_N_m.value)
      if (const auto f = chain.step("force"); f && f->from == "distance" && f->offset == 0.0)
        curve.spring_constant_N_m = {f->multiplier, "file"};

    piezo.add(contains(channels, "height") ? std::optional(reader.channel("height")) : std::nullopt);
    std::optional<std::vector<double>> sensor;
    for (const char* name : {"strainGaugeHeight", "measuredHeight", "capacitiveSensorHeight"})
      if (!sensor && contains(channels, name)) sensor = reader.channel(name);
    measured.add(sensor);

    InstrumentSegment segment;
    segment.name = segment_kind(seg, source.archive.path(), member);
    segment.duration_s = segment_number(seg, "duration");
    const auto z_start = segment_number(seg, "settings.segment-settings.z-start");
    const auto z_end = segment_number(seg, "settings.segment-settings.z-end");
    if (segment.duration_s && *segment.duration_s > 0 && z_start && z_end && segment.name != "pause")
      segment.speed_m_s = std::abs(*z_start - *z_end) / *segment.duration_s;
    if (segment.duration_s && count > 0) {
      std::vector<double> t(reader.points);
      for (std::size_t i = 0; i < t.size(); ++i) t[i] = t0 + *segment.duration_s * static_cast<double>(i) / count;
      time.add(t);
      t0 += *segment.duration_s;
    } else {
      time.add(std::nullopt);
    }
    if (n == 0)
      if (auto stamp = segment_value(seg, "time-stamp")) curve.metadata.emplace_back("time_stamp", *stamp);
    segment.end = reader.points;  // a length here; add_segment places it
    add_segment(curve, segment);
  }
  if (curve.segments.empty())
    throw InputError(curve.file, source.prefix + "segments/0/segment-header.properties",
                     "missing from the archive: a JPK force curve has at least one segment");
  columns.store(curve);
  for (const auto& [key, name] : {std::pair{"force-scan-series.description.instrument", "instrument"},
                                  {"force-scan-series.description.source-software", "software_version"},
                                  {"force-scan-series.header.position.x", "position_x_m"},
                                  {"force-scan-series.header.position.y", "position_y_m"}})
    if (auto v = source.header.get(key)) curve.metadata.emplace_back(name, *v);
  return curve;
}

}  // namespace sootfit::io::instrument
