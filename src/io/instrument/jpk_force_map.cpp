// JPK .jpk-force-map: a grid of force curves in one zip archive, curve N
// under index/N/ (header.properties, segments/...), the channel
// descriptions in shared-data/header.properties.
#include "jpk_archive.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"

namespace sootfit::io::instrument {

std::vector<InstrumentCurve> read_jpk_force_map(const std::string& path) {
  const ZipArchive archive(path);
  const Properties shared = shared_properties(archive);
  std::vector<InstrumentCurve> curves;
  for (std::size_t n = 0;; ++n) {
    const std::string prefix = "index/" + std::to_string(n) + "/";
    if (!archive.has(prefix + "header.properties")) break;
    const Properties header(archive.read(prefix + "header.properties"), path, prefix + "header.properties");
    curves.push_back(read_jpk_curve({archive, prefix, shared, header, n, "JPK force map (.jpk-force-map)"}));
  }
  if (curves.empty())
    throw InputError(path, "index/0/header.properties", "missing from the archive: a force map has its curves under index/N/");
  return curves;
}

}  // namespace sootfit::io::instrument
