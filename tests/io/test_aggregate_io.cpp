#include "sootfit/io/aggregate_io.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/scratch.hpp"
#include "sootfit/core/errors.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::InputError;
using sootfit::io::AggregateFormat;
using sootfit::io::AggregateGeometry;
using sootfit::io::read_aggregate;
using sootfit::io::write_aggregate;
using sootfit::test::slurp;

constexpr AggregateFormat kAllFormats[] = {AggregateFormat::Mackowski, AggregateFormat::Vtk,
                                           AggregateFormat::Xyz};
constexpr double kRadius = 14e-9;  // particle radius R, metres

const std::string kDataDir = SOOTFIT_SHARED_DATA_DIR "/aggregates/";

class AggregateIo : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_file(const std::string& name, const std::string& content) const {
    sootfit::test::write_text(path(name), content);
    return path(name);
  }

  // Reading `content` as `format` throws one InputError naming the file, the
  // place `where` ("line 3", "line 2, end of file") and saying `problem`.
  void expect_input_error(const std::string& content, AggregateFormat format,
                          const std::string& where, const std::string& problem) const {
    SCOPED_TRACE("format " + sootfit::io::to_string(format) + ", content:\n" + content);
    const std::string file = write_file("bad." + sootfit::io::to_string(format), content);
    try {
      read_aggregate(file, format, kRadius);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.where(), where) << message;
      EXPECT_NE(message.find(file), std::string::npos) << message;
      EXPECT_NE(message.find(where), std::string::npos) << message;
      EXPECT_NE(message.find(problem), std::string::npos) << message;
    }
  }

  const sootfit::test::ScratchDir scratch_{"aggregate_io"};
  const fs::path& dir_ = scratch_.path();
};

// ---------------------------------------------------------------- real files

TEST_F(AggregateIo, ReadsMackowskiFileAndParticlesTouch) {
  const auto geometry =
      read_aggregate(kDataDir + "mackowski_N150.txt", AggregateFormat::Mackowski, kRadius);
  ASSERT_EQ(geometry.positions_m.size(), 150u);
  // The file is in units of R and its particles touch: every particle's
  // nearest neighbour is at distance 2 (in units of R), i.e. 2R in metres.
  for (std::size_t i = 0; i < geometry.positions_m.size(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < geometry.positions_m.size(); ++j)
      if (j != i)
        nearest = std::min(nearest, (geometry.positions_m[i] - geometry.positions_m[j]).norm());
    EXPECT_NEAR(nearest, 2 * kRadius, 1e-3 * 2 * kRadius) << "particle " << i;
  }
}

TEST_F(AggregateIo, ReadsDepositedVtkFileRestingOnTheSubstrate) {
  const auto geometry =
      read_aggregate(kDataDir + "aggregate5_deposited_N150.vtk", AggregateFormat::Vtk, kRadius);
  ASSERT_EQ(geometry.positions_m.size(), 150u);
  // The deposited aggregate rests on the plane z = 0: its lowest particles are
  // at z = 1 in units of R, i.e. z = R in metres.
  double lowest = std::numeric_limits<double>::infinity();
  for (const auto& p : geometry.positions_m) lowest = std::min(lowest, p.z());
  EXPECT_NEAR(lowest, kRadius, 1e-3 * kRadius);
}

TEST_F(AggregateIo, ToleratesWhitespaceBlankLinesCommentsAndCrlf) {
  const auto mackowski = read_aggregate(
      write_file("a.txt", "\n  1.\t 1  2\t3\r\n\n\t\n1. -4 +5 6e0\n"), AggregateFormat::Mackowski,
      2.0);
  ASSERT_EQ(mackowski.positions_m.size(), 2u);
  EXPECT_EQ(mackowski.positions_m[0], Eigen::Vector3d(2, 4, 6));
  EXPECT_EQ(mackowski.positions_m[1], Eigen::Vector3d(-8, 10, 12));

  const auto xyz = read_aggregate(
      write_file("a.xyz", "# made by hand\nx_nm y_nm z_nm\n1 2 3\n  # a comment\n\n4, 5 ,6\n"),
      AggregateFormat::Xyz, 0.5);
  ASSERT_EQ(xyz.positions_m.size(), 2u);
  EXPECT_EQ(xyz.positions_m[0], Eigen::Vector3d(0.5, 1, 1.5));
  EXPECT_EQ(xyz.positions_m[1], Eigen::Vector3d(2, 2.5, 3));

  const auto vtk = read_aggregate(write_file("a.vtk",
                                             "# vtk DataFile Version 2.0\n\nascii\n"
                                             "DATASET   POLYDATA\npoints 3 Float\n"
                                             "1 2\n3 4 5 6\n\n7 8 9\n"
                                             "VERTICES 3 6\n1 0\n1 1\n1 2\n"
                                             "POINT_DATA 3\nSCALARS r float 1\n"),
                                  AggregateFormat::Vtk, 1.0);
  ASSERT_EQ(vtk.positions_m.size(), 3u);
  EXPECT_EQ(vtk.positions_m[2], Eigen::Vector3d(7, 8, 9));
}

// ---------------------------------------------------------------- round trips

AggregateGeometry awkward_geometry(double scale_m) {
  AggregateGeometry geometry;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.37 * i + 0.1;
    geometry.positions_m.emplace_back(scale_m * std::sin(t) / 3, -scale_m * std::cos(7 * t) * 1e3,
                                      scale_m * (std::exp(t / 5) - 1.0 / 7));
  }
  geometry.positions_m.emplace_back(-0.0, 0.1 * scale_m, 1e-12 * scale_m);
  return geometry;
}

TEST_F(AggregateIo, RoundTripIsBitwiseForEveryFormat) {
  // 2^-26 m is about 14.9 nm, a realistic particle radius; with a power-of-two
  // unit, dividing on write and multiplying on read are both exact.
  for (const double unit : {1.0, 0x1p-26}) {
    const AggregateGeometry written = awkward_geometry(10 * unit);
    for (const auto format : kAllFormats) {
      SCOPED_TRACE(sootfit::io::to_string(format) + ", unit " + std::to_string(unit));
      const std::string file = path("round_trip." + sootfit::io::to_string(format));
      write_aggregate(file, written, format, unit);
      const AggregateGeometry read = read_aggregate(file, format, unit);
      ASSERT_EQ(read.positions_m.size(), written.positions_m.size());
      for (std::size_t i = 0; i < read.positions_m.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(read.positions_m[i][k], written.positions_m[i][k]) << "particle " << i;
          EXPECT_EQ(std::signbit(read.positions_m[i][k]), std::signbit(written.positions_m[i][k]));
        }
    }
  }
}

TEST_F(AggregateIo, RoundTripIsWithinOneUlpForAnyUnit) {
  const AggregateGeometry written = awkward_geometry(10 * kRadius);
  for (const auto format : kAllFormats) {
    const std::string file = path("round_trip." + sootfit::io::to_string(format));
    write_aggregate(file, written, format, kRadius);
    const AggregateGeometry read = read_aggregate(file, format, kRadius);
    ASSERT_EQ(read.positions_m.size(), written.positions_m.size());
    for (std::size_t i = 0; i < read.positions_m.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const double w = written.positions_m[i][k], r = read.positions_m[i][k];
        EXPECT_TRUE(r == w || r == std::nextafter(w, 1.0) || r == std::nextafter(w, -1.0))
            << "particle " << i << ": wrote " << w << ", read " << r;
      }
  }
}

TEST_F(AggregateIo, WriteReplacesTheFileAndLeavesNoTemporary) {
  const std::string file = write_file("out.vtk", "old content\n");
  write_aggregate(file, awkward_geometry(kRadius), AggregateFormat::Vtk, kRadius);
  EXPECT_TRUE(slurp(file).starts_with("# vtk DataFile Version"));
  EXPECT_FALSE(fs::exists(file + ".tmp"));
}

TEST_F(AggregateIo, WriteFailuresLeaveNothingBehind) {
  const std::string missing_dir = path("no/such/dir/out.txt");
  EXPECT_THROW(write_aggregate(missing_dir, awkward_geometry(kRadius), AggregateFormat::Mackowski,
                               kRadius),
               std::runtime_error);

  const std::string file = path("out.txt");
  AggregateGeometry bad = awkward_geometry(kRadius);
  bad.positions_m[3].y() = std::nan("");
  EXPECT_THROW(write_aggregate(file, bad, AggregateFormat::Mackowski, kRadius),
               std::invalid_argument);
  EXPECT_THROW(write_aggregate(file, {}, AggregateFormat::Mackowski, kRadius),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file + ".tmp"));
}

// ---------------------------------------------------------------- format names

TEST_F(AggregateIo, FormatNamesAndExtensions) {
  for (const auto format : kAllFormats)
    EXPECT_EQ(sootfit::io::aggregate_format_from_string(sootfit::io::to_string(format)), format);
  EXPECT_EQ(sootfit::io::aggregate_format_from_string("VTK"), AggregateFormat::Vtk);
  try {
    sootfit::io::aggregate_format_from_string("pdb", "run.json", "key aggregate.format");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "run.json: key aggregate.format: expected an aggregate format `mackowski`, `vtk` "
              "or `xyz`, found `pdb`");
  }

  using sootfit::io::format_from_extension;
  EXPECT_EQ(format_from_extension("a/mackowski_N150.txt"), AggregateFormat::Mackowski);
  EXPECT_EQ(format_from_extension("b.DAT"), AggregateFormat::Mackowski);
  EXPECT_EQ(format_from_extension("c.vtk"), AggregateFormat::Vtk);
  EXPECT_EQ(format_from_extension("d.csv"), AggregateFormat::Xyz);
  EXPECT_EQ(format_from_extension("e.xyz"), AggregateFormat::Xyz);
  EXPECT_THROW(format_from_extension("f.pdb"), InputError);
  EXPECT_THROW(format_from_extension("no_extension"), InputError);
}

// ---------------------------------------------------------------- bad input

TEST_F(AggregateIo, MissingOrUnreadableFile) {
  for (const std::string& file : {path("does_not_exist.txt"), dir_.string()}) {
    try {
      read_aggregate(file, AggregateFormat::Mackowski, kRadius);
      ADD_FAILURE() << "no InputError for " << file;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("cannot"), std::string::npos) << e.what();
    }
  }
}

TEST_F(AggregateIo, EmptyFileHasNoParticles) {
  expect_input_error("", AggregateFormat::Mackowski, "line 1, end of file", "no particles");
  expect_input_error("\n  \n\t\n", AggregateFormat::Mackowski, "line 3, end of file",
                     "no particles");
  expect_input_error("x,y,z\n# nothing yet\n", AggregateFormat::Xyz, "line 2, end of file",
                     "no particles");
  expect_input_error("", AggregateFormat::Xyz, "line 1, end of file", "expected a header line");
  expect_input_error("", AggregateFormat::Vtk, "line 1, end of file",
                     "expected the legacy VTK header");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n",
                     AggregateFormat::Vtk, "line 5", "no particles");
}

TEST_F(AggregateIo, NonNumericField) {
  expect_input_error("1. 1 2 3\n1. 4 5 6\n1. 7 abc 9\n", AggregateFormat::Mackowski, "line 3",
                     "expected a number, found `abc`");
  expect_input_error("x,y,z\n1,2,3\n1,2.5.1,3\n", AggregateFormat::Xyz, "line 3",
                     "expected a number, found `2.5.1`");
  expect_input_error("x,y,z\n1,,3\n", AggregateFormat::Xyz, "line 2",
                     "expected a number, found ``");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n"
                     "1 2 3\n4 5 6e\n",
                     AggregateFormat::Vtk, "line 7", "expected a number, found `6e`");
}

TEST_F(AggregateIo, WrongNumberOfFields) {
  expect_input_error("1. 1 2 3\n1. 4 5\n", AggregateFormat::Mackowski, "line 2",
                     "expected 4 numbers `1. x y z`, found 3");
  expect_input_error("x,y,z\n1,2,3,4\n", AggregateFormat::Xyz, "line 2",
                     "expected 3 numbers `x,y,z`, found 4");
  expect_input_error("x y z\n1 2 3\n1 2\n", AggregateFormat::Xyz, "line 3",
                     "expected 3 numbers `x,y,z`, found 2");
  expect_input_error("1,2,3\n", AggregateFormat::Xyz, "line 1", "expected a header line `x,y,z`");
}

TEST_F(AggregateIo, NonFiniteNumber) {
  expect_input_error("1. 1 2 3\n1. nan 5 6\n", AggregateFormat::Mackowski, "line 2",
                     "expected a finite number, found `nan`");
  expect_input_error("x,y,z\n1,2,3\n\n1,2,inf\n", AggregateFormat::Xyz, "line 4",
                     "expected a finite number, found `inf`");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n"
                     "1 -INF 3\n",
                     AggregateFormat::Vtk, "line 6", "expected a finite number, found `-INF`");
}

TEST_F(AggregateIo, NonPositiveRadiusColumn) {
  expect_input_error("1. 1 2 3\n0. 4 5 6\n", AggregateFormat::Mackowski, "line 2",
                     "expected a positive radius");
}

// The spheres are monodisperse: every row has the radius of the first, which
// comes back in metres (here 1 file unit = kRadius).
TEST_F(AggregateIo, MackowskiRadiusColumnIsOneRadius) {
  expect_input_error("1. 0 0 0\n1.5 2 0 0\n", AggregateFormat::Mackowski, "line 2",
                     "expected the radius of the first sphere, 1, in the first column (the spheres all have one "
                     "radius), found `1.5`");
  const auto geometry = read_aggregate(kDataDir + "mackowski_N50.txt", AggregateFormat::Mackowski, kRadius);
  ASSERT_TRUE(geometry.sphere_radius_m.has_value());
  EXPECT_EQ(*geometry.sphere_radius_m, kRadius);
}

TEST_F(AggregateIo, VtkPointCountMismatch) {
  const std::string header = "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n";
  expect_input_error(header + "POINTS 3 float\n1 2 3 4 5 6\nVERTICES 3 6\n", AggregateFormat::Vtk,
                     "line 7",
                     "found `VERTICES` after 6 of the 9 coordinates announced by `POINTS 3` on "
                     "line 5");
  expect_input_error(header + "POINTS 3 double\n1 2 3\n4 5 6\n7 8\n", AggregateFormat::Vtk,
                     "line 8, end of file", "file ends after 8 of the 9 coordinates");
  expect_input_error(header + "POINTS 2 float\n1 2 3 4 5 6 7\n", AggregateFormat::Vtk, "line 6",
                     "more numbers than the 6 coordinates");
}

TEST_F(AggregateIo, VtkRejectsOtherKindsOfFile) {
  expect_input_error("1. 1 2 3\n", AggregateFormat::Vtk, "line 1",
                     "expected the legacy VTK header `# vtk DataFile Version x.x`");
  expect_input_error("# vtk DataFile Version 3.0\nt\nBINARY\n", AggregateFormat::Vtk, "line 3",
                     "binary VTK files are not supported");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n",
                     AggregateFormat::Vtk, "line 4",
                     "expected `DATASET POLYDATA`, found `DATASET UNSTRUCTURED_GRID`");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 int\n",
                     AggregateFormat::Vtk, "line 5", "expected `POINTS n float|double`");
  expect_input_error("# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS -3 float\n",
                     AggregateFormat::Vtk, "line 5", "expected `POINTS n float|double`");
}

TEST_F(AggregateIo, NonPositiveLengthUnit) {
  // The length unit is not in the file, so the error names the file but no line.
  const std::string file = write_file("good.txt", "1. 1 2 3\n");
  for (const double unit : {0.0, -kRadius, std::nan(""), std::numeric_limits<double>::infinity()}) {
    SCOPED_TRACE("unit " + std::to_string(unit));
    for (const bool reading : {true, false}) {
      try {
        if (reading)
          read_aggregate(file, AggregateFormat::Mackowski, unit);
        else
          write_aggregate(file, awkward_geometry(kRadius), AggregateFormat::Mackowski, unit);
        ADD_FAILURE() << "no InputError";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), file);
        EXPECT_NE(std::string(e.what()).find("length unit must be a positive"), std::string::npos)
            << e.what();
      }
    }
  }
  EXPECT_EQ(slurp(file), "1. 1 2 3\n");  // the refused write left the file alone
}

}  // namespace
