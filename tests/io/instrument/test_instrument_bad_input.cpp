// Bad instrument files: each is one InputError naming the file and what is
// wrong (archive member, key, byte offset), and a binary file's bytes are
// never echoed. The damaged files are made here at run time from copies of
// the shared instrument files (never copied into the repository).
#include <zip.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../../support/scratch.hpp"
#include "instrument_files.hpp"
#include "sootfit/core/errors.hpp"
#include "sootfit/io/instrument/instrument_curve.hpp"
#include "sootfit/io/measured_curve.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::InputError;
using sootfit::io::read_instrument_file;
using sootfit::test::ScratchDir;
using sootfit::test::slurp;
using sootfit::test::write_text;

const std::string kSpot3Path = sootfit::test::instrument_file(sootfit::test::kSpot3);
const std::string kIgorPath = sootfit::test::instrument_file(sootfit::test::kIgor);

// The message of the InputError reading `path` throws ("" if none).
std::string error_of(const std::string& path) {
  try {
    read_instrument_file(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool printable(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c >= 0x7F) return false;
  return true;
}

// A copy of spot3 with segments/0/channels/height.dat replaced by `bytes`.
void replace_member(const fs::path& archive, const std::string& member, const std::string& bytes) {
  int code = 0;
  zip_t* z = zip_open(archive.c_str(), 0, &code);
  ASSERT_NE(z, nullptr);
  zip_source_t* source = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
  ASSERT_GE(zip_file_add(z, member.c_str(), source, ZIP_FL_OVERWRITE), 0);
  ASSERT_EQ(zip_close(z), 0);
}

TEST(InstrumentBadInput, TruncatedZip) {
  const ScratchDir dir("instrument_bad");
  const std::string bytes = slurp(kSpot3Path);
  const fs::path path = dir / "truncated.jpk-force";
  write_text(path, bytes.substr(0, bytes.size() / 2));
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string()), std::string::npos) << error;
  EXPECT_NE(error.find("not a readable zip archive (truncated or corrupt)"), std::string::npos) << error;
}

TEST(InstrumentBadInput, CorruptZipMember) {
  const ScratchDir dir("instrument_bad");
  std::string bytes = slurp(kSpot3Path);
  // Inside the first member's compressed data (its local header is 30 bytes + the name).
  for (std::size_t i = 60; i < 400; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
  const fs::path path = dir / "corrupt.jpk-force";
  write_text(path, bytes);
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string()), std::string::npos) << error;
  EXPECT_TRUE(error.find("damaged member") != std::string::npos || error.find("not a readable zip") != std::string::npos ||
              error.find("header.properties") != std::string::npos)
      << error;
}

TEST(InstrumentBadInput, ChannelShorterThanItsHeaderSays) {
  const ScratchDir dir("instrument_bad");
  const fs::path path = dir / "short.jpk-force";
  fs::copy_file(kSpot3Path, path);
  replace_member(path, "segments/0/channels/height.dat", std::string(1000, '\0'));
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string() + ": segments/0/channels/height.dat"), std::string::npos) << error;
  EXPECT_NE(error.find("holds 1000 bytes (500 values of 2 bytes) but the segment header says 2000 points"),
            std::string::npos)
      << error;
}

TEST(InstrumentBadInput, IgorWaveOfAnotherVersion) {
  const ScratchDir dir("instrument_bad");
  std::string bytes = slurp(kIgorPath);
  bytes[0] = 3;  // version 3, little-endian
  const fs::path path = dir / "v3.ibw";
  write_text(path, bytes);
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string() + ": header field version"), std::string::npos) << error;
  EXPECT_NE(error.find("only Igor binary wave version 5 is read"), std::string::npos) << error;
}

TEST(InstrumentBadInput, IgorWaveInTheWrongByteOrder) {
  const ScratchDir dir("instrument_bad");
  std::string bytes = slurp(kIgorPath);
  std::swap(bytes[0], bytes[1]);  // the version now reads 5 big-endian; the rest is little-endian
  const fs::path path = dir / "swapped.ibw";
  write_text(path, bytes);
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find("checksum fails when read big-endian: wrong byte order or a corrupt header"), std::string::npos)
      << error;
}

TEST(InstrumentBadInput, IgorWaveCutShort) {
  const ScratchDir dir("instrument_bad");
  const fs::path path = dir / "cut.ibw";
  write_text(path, slurp(kIgorPath).substr(0, 5000));
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find("the file ends inside the data (it is 5000 bytes long)"), std::string::npos) << error;
}

// A binary file where a text table is expected: named, never echoed.
TEST(InstrumentBadInput, BinaryFileWhereATextTableIsExpected) {
  const ScratchDir dir("instrument_bad");
  const fs::path path = dir / "curve.csv";
  std::string bytes;
  for (int i = 0; i < 4096; ++i) bytes += static_cast<char>((i * 7919) % 256);
  write_text(path, bytes);
  for (const auto& read : {+[](const std::string& p) { read_instrument_file(p); },
                           +[](const std::string& p) { sootfit::io::read_measured_curve(p); }}) {
    try {
      read(path.string());
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      const std::string error = e.what();
      EXPECT_NE(error.find(path.string() + ": binary file; the formats read are JPK"), std::string::npos) << error;
      EXPECT_TRUE(printable(error)) << error;
      EXPECT_LT(error.size(), 600u);
    }
  }
}

// A text export with a cell that is not a number: the line and the column, quoted safely.
TEST(InstrumentBadInput, JpkTextExportWithABadCell) {
  const ScratchDir dir("instrument_bad");
  std::string text = slurp(sootfit::test::instrument_test_file("jpk_text_export_force.txt"));
  text.replace(text.find("4.800000E-06"), 12, "4.8\x01\x02\x03xyz");
  const fs::path path = dir / "bad.txt";
  write_text(path, text);
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string() + ": line 17, column height: expected a number, found `4.8???xyz`"),
            std::string::npos)
      << error;
}

TEST(InstrumentBadInput, NtmdtRowWithTwoCells) {
  const ScratchDir dir("instrument_bad");
  const fs::path path = dir / "ntmdt.txt";
  write_text(path, "-10,5\t1,2\t1,3\n-9,5\t1,2\n");
  const std::string error = error_of(path.string());
  EXPECT_NE(error.find(path.string() + ": line 2: expected 3 tab-separated cells"), std::string::npos) << error;
}

}  // namespace
