// JPK .jpk-force: one force curve in a zip archive (header.properties,
// optionally shared-data/header.properties, segments/N/...).
#include "jpk_archive.hpp"
#include "readers.hpp"

namespace sootfit::io::instrument {

std::vector<InstrumentCurve> read_jpk_force(const std::string& path) {
  const ZipArchive archive(path);
  const Properties shared = shared_properties(archive);
  const Properties header(archive.read("header.properties"), path, "header.properties");
  return {read_jpk_curve({archive, "", shared, header, 0, "JPK force curve (.jpk-force)"})};
}

}  // namespace sootfit::io::instrument
