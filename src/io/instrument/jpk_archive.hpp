#pragma once
// One JPK force curve inside an archive (shared by the .jpk-force and
// .jpk-force-map readers): <prefix>segments/N/segment-header.properties and
// <prefix>segments/N/channels/*.dat, with the channel descriptions either in
// the segment header (channel.<name>.*) or in shared-data/header.properties
// (lcd-info.<n>.*, referred to by channel.<name>.lcd-info.*).
#include <cstddef>
#include <string>

#include "properties.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "zip_archive.hpp"

namespace sootfit::io::instrument {

struct JpkCurveSource {
  const ZipArchive& archive;
  std::string prefix;        // "" for a single curve, "index/N/" in a map
  const Properties& shared;  // shared-data/header.properties (empty if none)
  const Properties& header;  // the curve's header.properties
  std::size_t index = 0;
  std::string format;
};

InstrumentCurve read_jpk_curve(const JpkCurveSource& source);

// shared-data/header.properties if the archive has it, else empty properties.
Properties shared_properties(const ZipArchive& archive);

}  // namespace sootfit::io::instrument
