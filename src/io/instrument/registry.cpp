// Which reader takes a file: by extension where it names the format
// (.jpk-force, .jpk-force-map, .ibw), else by content (a zip archive with
// index/ is a force map, any other zip a force curve; an Igor wave's version
// field; the first line of a text export; Nanoscope's column names).
#include <cctype>
#include <filesystem>
#include <fstream>

#include "file_bytes.hpp"
#include "readers.hpp"
#include "sootfit/core/errors.hpp"
#include "zip_archive.hpp"

namespace sootfit::io {
namespace {

using namespace instrument;

enum class Format { None, JpkForce, JpkForceMap, Igor, JpkText, NtmdtText, AfmWorkshop, Nanoscope };

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

std::string first_line(std::string_view text) {
  if (starts_with(text, "\xEF\xBB\xBF")) text.remove_prefix(3);
  const auto end = text.find_first_of("\r\n");
  return std::string(text.substr(0, end));
}

bool igor_version_5(std::string_view bytes) {
  if (bytes.size() < 2) return false;
  const auto b0 = static_cast<unsigned char>(bytes[0]), b1 = static_cast<unsigned char>(bytes[1]);
  return (b0 == 5 && b1 == 0) || (b0 == 0 && b1 == 5);
}

// NT-MDT Nova: rows of three numbers separated by tabs, with decimal commas.
bool ntmdt_row(const std::string& line) {
  std::size_t tabs = 0;
  for (char c : line) {
    if (c == '\t') ++tabs;
    else if (!(std::isdigit(static_cast<unsigned char>(c)) || c == ',' || c == '-' || c == '+' || c == 'E' || c == 'e'))
      return false;
  }
  return tabs == 2;
}

Format detect(const std::string& path, const std::string& head) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".jpk-force-map") return Format::JpkForceMap;
  if (ext == ".jpk-force") return Format::JpkForce;
  if (ext == ".ibw") return Format::Igor;
  if (starts_with(head, "PK\x03\x04") || starts_with(head, "PK\x05\x06"))
    return head.find("index/") != std::string::npos ? Format::JpkForceMap : Format::JpkForce;
  if (igor_version_5(head) && looks_binary(head)) return Format::Igor;
  if (looks_binary(head)) return Format::None;
  const std::string line = first_line(head);
  if (starts_with(line, "# TEXT EXPORT") || head.find("\n# columns:") != std::string::npos) return Format::JpkText;
  if (starts_with(line, "Force-Distance Curve")) return Format::AfmWorkshop;
  std::string l = line;
  if (!l.empty() && l.back() == '\r') l.pop_back();
  if (ntmdt_row(l)) return Format::NtmdtText;
  if (looks_like_nanoscope(head)) return Format::Nanoscope;
  return Format::None;
}

}  // namespace

std::string instrument_formats() {
  return "JPK .jpk-force and .jpk-force-map archives and JPK text exports (# columns:), Asylum Research .ibw "
         "(Igor binary wave 5), NT-MDT Nova text exports (three tab-separated columns), AFM Workshop CSV "
         "(Force-Distance Curve), Bruker Nanoscope text exports (Defl_V_Ex, Calc_Ramp_Ex_nm, ...), and the project's "
         "CSV table (a header with units)";
}

bool is_instrument_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  return detect(path, read_file_head(path)) != Format::None;
}

std::vector<InstrumentCurve> read_instrument_file(const std::string& path, const CalibrationOverrides& overrides) {
  const std::string bytes = read_file_bytes(path);
  std::vector<InstrumentCurve> curves;
  switch (detect(path, bytes.substr(0, 65536))) {
    case Format::JpkForce: curves = read_jpk_force(path); break;
    case Format::JpkForceMap: curves = read_jpk_force_map(path); break;
    case Format::Igor: curves = read_igor_ibw(path, bytes); break;
    case Format::JpkText: curves = read_jpk_text(path, bytes); break;
    case Format::NtmdtText: curves = read_ntmdt_text(path, bytes); break;
    case Format::AfmWorkshop: curves = read_afm_workshop(path, bytes); break;
    case Format::Nanoscope: curves = read_nanoscope_text(path, bytes); break;
    case Format::None:
      throw InputError(path, "", std::string(looks_binary(bytes) ? "binary file" : "not an instrument file") +
                                     "; the formats read are " + instrument_formats());
  }
  for (InstrumentCurve& c : curves) calibrate(c, overrides);
  return curves;
}

}  // namespace sootfit::io
