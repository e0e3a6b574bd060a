#include "sootfit/io/measured_curve.hpp"

#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/scratch.hpp"
#include "sootfit/core/errors.hpp"

namespace {

namespace fs = std::filesystem;
using sootfit::InputError;
using sootfit::io::CurveAxis;
using sootfit::io::CurveReadOptions;
using sootfit::io::read_measured_curve;

const std::string kSample =
    SOOTFIT_SHARED_DATA_DIR "/afm/aggregate5_experiment_force_displacement.csv";

// Equal to `expected` within a few ulps, point by point.
void expect_values(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) EXPECT_DOUBLE_EQ(actual[i], expected[i]) << i;
}

class MeasuredCurve : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string write_file(const std::string& name, const std::string& content) const {
    sootfit::test::write_text(path(name), content);
    return path(name);
  }

  sootfit::io::MeasuredCurve read(const std::string& content,
                                  const CurveReadOptions& options = {}) const {
    return read_measured_curve(write_file("curve.csv", content), options);
  }

  // Reading `content` throws one InputError naming the file, the place `where`
  // ("line 3" or "line 3, column 'nN'") and containing every one of `problems`.
  void expect_error(const std::string& content, const std::string& where,
                    std::initializer_list<std::string> problems,
                    const CurveReadOptions& options = {}) const {
    SCOPED_TRACE("content:\n" + content);
    const std::string file = write_file("bad.csv", content);
    try {
      read_measured_curve(file, options);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(e.file(), file);
      EXPECT_EQ(e.where(), where) << message;
      EXPECT_NE(message.find(file), std::string::npos) << message;
      EXPECT_NE(message.find(where), std::string::npos) << message;
      for (const auto& problem : problems)
        EXPECT_NE(message.find(problem), std::string::npos) << "missing `" << problem << "` in "
                                                            << message;
    }
  }

  const sootfit::test::ScratchDir scratch_{"measured_curve"};
  const fs::path& dir_ = scratch_.path();
};

// ---------------------------------------------------------------- the sample file

// Header `um,nN` behind a byte-order mark, 253 rows of one increasing sweep.
TEST_F(MeasuredCurve, ReadsSampleFileAsOneIncreasingDisplacementSweep) {
  const auto curve = read_measured_curve(kSample);
  EXPECT_EQ(curve.file, kSample);
  EXPECT_EQ(curve.axis, CurveAxis::Displacement);
  EXPECT_EQ(curve.axis_column, "um");
  EXPECT_EQ(curve.force_column, "nN");
  ASSERT_EQ(curve.segments.size(), 1u);
  const auto& segment = curve.segments[0];
  EXPECT_EQ(segment.name, "all");
  ASSERT_EQ(segment.axis.size(), 253u);
  ASSERT_EQ(segment.force_N.size(), 253u);
  ASSERT_EQ(segment.line.size(), 253u);
  EXPECT_DOUBLE_EQ(segment.axis[0], -0.2e-6);
  EXPECT_DOUBLE_EQ(segment.force_N[0], 0.499e-9);
  EXPECT_EQ(segment.line[0], 2);
  EXPECT_EQ(segment.line.back(), 254);
  for (std::size_t i = 1; i < segment.axis.size(); ++i)
    EXPECT_GT(segment.axis[i], segment.axis[i - 1]) << "point " << i;
}

// ---------------------------------------------------------------- header styles

// Underscore units, comma-separated; time is an axis of its own kind.
TEST_F(MeasuredCurve, ReadsUnderscoreUnitsAsTimeAxis) {
  const auto curve = read("time_s,force_N\n0,1e-9\n0.5,2e-9\n1,3e-9\n");
  EXPECT_EQ(curve.axis, CurveAxis::Time);
  EXPECT_EQ(curve.axis_column, "time_s");
  EXPECT_EQ(curve.force_column, "force_N");
  ASSERT_EQ(curve.segments.size(), 1u);
  expect_values(curve.segments[0].axis, {0, 0.5, 1});
  expect_values(curve.segments[0].force_N, {1e-9, 2e-9, 3e-9});
  EXPECT_EQ(curve.segments[0].line, (std::vector<int>{2, 3, 4}));
}

// Square-bracket units, semicolon-separated; ms and nN are converted to SI.
TEST_F(MeasuredCurve, ReadsBracketUnitsWithSemicolons) {
  const auto curve = read("t [ms];F [nN]\n1;2\n2;-3.5\n");
  EXPECT_EQ(curve.axis, CurveAxis::Time);
  EXPECT_EQ(curve.axis_column, "t [ms]");
  EXPECT_EQ(curve.force_column, "F [nN]");
  ASSERT_EQ(curve.segments.size(), 1u);
  EXPECT_DOUBLE_EQ(curve.segments[0].axis[1], 2e-3);
  EXPECT_DOUBLE_EQ(curve.segments[0].force_N[1], -3.5e-9);
}

// Parenthesised units, tab-separated.
TEST_F(MeasuredCurve, ReadsParenthesisedUnitsWithTabs) {
  const auto curve = read("z (um)\tforce (pN)\n0.1\t5\n0.2\t6\n");
  EXPECT_EQ(curve.axis, CurveAxis::Displacement);
  EXPECT_EQ(curve.axis_column, "z (um)");
  EXPECT_DOUBLE_EQ(curve.segments.at(0).axis[0], 0.1e-6);
  EXPECT_DOUBLE_EQ(curve.segments.at(0).force_N[1], 6e-12);
}

// Whitespace-separated with a units row; the first time/length column is the
// axis unless another is named; the unused `index` column needs no unit (but a
// cell: whitespace cannot separate empty cells).
TEST_F(MeasuredCurve, ReadsUnitsRowWithWhitespace) {
  const std::string content =
      "index  time   height  force\n"
      "-      s      um      nN\n"
      "1      0.0    3.0     0.1\n"
      "2      0.1    2.0     0.2\n";
  const auto by_time = read(content);
  EXPECT_EQ(by_time.axis, CurveAxis::Time);
  EXPECT_EQ(by_time.axis_column, "time");
  EXPECT_EQ(by_time.force_column, "force");
  EXPECT_EQ(by_time.segments.at(0).line, (std::vector<int>{3, 4}));

  CurveReadOptions options;
  options.axis_column = "HEIGHT";  // any case
  const auto by_height = read(content, options);
  EXPECT_EQ(by_height.axis, CurveAxis::Displacement);
  EXPECT_EQ(by_height.axis_column, "height");
  EXPECT_DOUBLE_EQ(by_height.segments.at(0).axis[1], 2e-6);
  EXPECT_DOUBLE_EQ(by_height.segments.at(0).force_N[1], 0.2e-9);
}

// Whitespace-separated bracket units stay with their names; µ and μ spellings.
TEST_F(MeasuredCurve, ReadsWhitespaceBracketUnitsAndMicroSigns) {
  const auto spaced = read("z [nm]  F [µN]\n1 2\n2 3\n");
  EXPECT_EQ(spaced.axis_column, "z [nm]");
  EXPECT_EQ(spaced.force_column, "F [µN]");
  EXPECT_DOUBLE_EQ(spaced.segments.at(0).force_N[0], 2e-6);

  const auto greek = read("t_μs,F_uN\n1,2\n2,3\n");
  EXPECT_DOUBLE_EQ(greek.segments.at(0).axis[0], 1e-6);
  EXPECT_DOUBLE_EQ(greek.segments.at(0).force_N[0], 2e-6);
}

// A `#` comment block on top, comments and blank lines between rows; the line
// numbers of the points still count every line.
TEST_F(MeasuredCurve, SkipsCommentsAndBlankLines) {
  const auto curve = read(
      "# instrument: X\n  # spring constant: 0.1 N/m\n\n"
      "z_nm,F_nN\n1,1\n\n   # pause\n2,2\n");
  ASSERT_EQ(curve.segments.size(), 1u);
  EXPECT_EQ(curve.segments[0].line, (std::vector<int>{5, 8}));
  EXPECT_DOUBLE_EQ(curve.segments[0].axis[1], 2e-9);
}

// CRLF line ends, a byte-order mark and quoted cells.
TEST_F(MeasuredCurve, AcceptsCrlfBomAndQuotes) {
  const auto curve = read("\xEF\xBB\xBF\"z_nm\",\"F_nN\"\r\n1,10\r\n2,20\r\n");
  EXPECT_EQ(curve.axis_column, "z_nm");
  ASSERT_EQ(curve.segments.size(), 1u);
  EXPECT_DOUBLE_EQ(curve.segments[0].force_N[1], 20e-9);
}

// ---------------------------------------------------------------- segments

// A segment column groups points in file order; its values are any case and
// any of the instrument names.
TEST_F(MeasuredCurve, GroupsPointsBySegmentColumn) {
  const auto curve = read(
      "z_nm,F_nN,Segment\n0,1,extend\n1,2,Approach\n2,3,TRACE\n"
      "2,4,retract\n1,5,Retraction\n0,6,retrace\n");
  ASSERT_EQ(curve.segments.size(), 2u);
  EXPECT_EQ(curve.segments[0].name, "approach");
  expect_values(curve.segments[0].axis, {0, 1e-9, 2e-9});
  EXPECT_EQ(curve.segments[1].name, "retract");
  expect_values(curve.segments[1].axis, {2e-9, 1e-9, 0});
  EXPECT_EQ(curve.segments[1].line, (std::vector<int>{5, 6, 7}));
}

// An unsegmented V is split at its turning point, which belongs to the approach.
TEST_F(MeasuredCurve, SplitsVShapeAtTurningPoint) {
  const auto curve = read("z_nm,F_nN\n3,0\n2,0\n1,5\n2,-1\n3,-2\n4,0\n");
  ASSERT_EQ(curve.segments.size(), 2u);
  EXPECT_EQ(curve.segments[0].name, "approach");
  expect_values(curve.segments[0].axis, {3e-9, 2e-9, 1e-9});
  EXPECT_EQ(curve.segments[1].name, "retract");
  expect_values(curve.segments[1].axis, {2e-9, 3e-9, 4e-9});
  EXPECT_EQ(curve.segments[1].line, (std::vector<int>{5, 6, 7}));

  // The retract may start where the approach ended.
  const auto repeated = read("z_nm,F_nN\n0,0\n1,0\n2,0\n2,0\n1,0\n");
  ASSERT_EQ(repeated.segments.size(), 2u);
  EXPECT_EQ(repeated.segments[0].axis.size(), 3u);
  expect_values(repeated.segments[1].axis, {2e-9, 1e-9});
}

// Without splitting, a non-monotonic axis is an error at the first reversal.
TEST_F(MeasuredCurve, RejectsTurningPointWhenSplittingIsOff) {
  CurveReadOptions options;
  options.split_at_turning_point = false;
  expect_error("z_nm,F_nN\n1,0\n2,0\n1,0\n", "line 4, column 'z_nm'",
               {"non-monotonic", "line 3", "'all'", "segment column"}, options);
}

// ---------------------------------------------------------------- errors

TEST_F(MeasuredCurve, RejectsMissingFile) {
  const std::string file = path("missing.csv");
  try {
    read_measured_curve(file);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_measured_curve(dir_.string()), InputError);  // a directory
}

TEST_F(MeasuredCurve, RejectsFilesWithoutData) {
  expect_error("", "line 1", {"no header line"});
  expect_error("# only a comment\n\n", "line 2", {"no header line"});
  expect_error("z_nm,F_nN\n", "line 1", {"no data rows"});
  expect_error("z_nm,F_nN\n# nothing\n", "line 2", {"no data rows"});
  expect_error("z force\nnm nN\n", "line 2", {"no data rows"});  // header and units row only
}

TEST_F(MeasuredCurve, RejectsSingleColumn) {
  expect_error("z_nm\n1\n2\n", "line 1", {"at least 2 columns", "`z_nm`"});
}

TEST_F(MeasuredCurve, RejectsNonNumericCellNamingLineAndColumn) {
  expect_error("z_nm,F_nN\n1,2\n2,abc\n", "line 3, column 'F_nN'",
               {"expected a number", "`abc`"});
  expect_error("t [ms];F [nN]\n1;2\n;3\n", "line 3, column 't [ms]'", {"expected a number"});
}

TEST_F(MeasuredCurve, RejectsNanAndInfinity) {
  expect_error("z_nm,F_nN\n1,2\n2,nan\n", "line 3, column 'F_nN'", {"finite", "`nan`"});
  expect_error("z_nm,F_nN\n-inf,2\n", "line 2, column 'z_nm'", {"finite", "`-inf`"});
}

TEST_F(MeasuredCurve, RejectsDuplicatedAxisValue) {
  expect_error("z_nm,F_nN\n1,0\n2,0\n2,1\n3,0\n", "line 4, column 'z_nm'",
               {"duplicated axis value", "line 3", "'all'"});
  expect_error("z_nm,F_nN,segment\n1,0,approach\n2,0,approach\n2,1,approach\n3,0,retract\n",
               "line 4, column 'z_nm'", {"duplicated", "'approach'"});
}

TEST_F(MeasuredCurve, RejectsNonMonotonicAxisWithinSegment) {
  expect_error("z_nm,F_nN,segment\n1,0,approach\n3,0,approach\n2,1,approach\n1,0,retract\n",
               "line 4, column 'z_nm'", {"non-monotonic", "line 3", "'approach'"});
  // A W is split once, at its deepest point; the retract still turns back.
  expect_error("z_nm,F_nN\n5,0\n1,0\n3,0\n2,0\n4,0\n", "line 6, column 'z_nm'",
               {"non-monotonic", "'retract'"});
}

TEST_F(MeasuredCurve, RejectsUnknownUnitOfUsedColumn) {
  CurveReadOptions options;
  options.force_column = "F";
  expect_error("z [nm],F [V]\n1,2\n", "line 1, column 'F [V]'",
               {"unknown unit 'V'", "force", "N, mN, uN, µN, nN, pN"}, options);
  options.force_column = "force_lbs";
  expect_error("z_nm,force_lbs\n1,2\n", "line 1, column 'force_lbs'",
               {"unknown unit 'lbs'", "N, mN, uN, µN, nN, pN"}, options);
  // Found by unit: the column with the unknown unit is named in the message.
  expect_error("z [nm],F [V]\n1,2\n", "line 1", {"no force column", "`F [V]` (unknown unit 'V')"});
  // A units row with an unknown unit.
  options.force_column = "deflection";
  expect_error("z,deflection\nnm,V\n1,2\n", "line 2, column 'deflection'",
               {"unknown unit 'V'"}, options);
  // Unused columns may have any name and unit.
  EXPECT_NO_THROW(read("z_nm,F_nN,bias [V],comment\n1,2,3,x\n"));
}

TEST_F(MeasuredCurve, RejectsMissingAxisOrForceColumn) {
  expect_error("height,F_nN\n1,2\n", "line 1",
               {"no axis column found", "s, ms, us, µs, ns, m, mm, um, µm, nm, pm",
                "headers seen: `height`, `F_nN`"});
  expect_error("t_s,z_nm\n1,2\n", "line 1", {"no force column found", "`t_s`, `z_nm`"});
  CurveReadOptions options;
  options.axis_column = "zz";
  expect_error("z_nm,F_nN\n1,2\n", "line 1", {"no column named 'zz'", "`z_nm`, `F_nN`"}, options);
  options.axis_column = "F_nN";
  expect_error("z_nm,F_nN\n1,2\n", "line 1, column 'F_nN'", {"wrong unit 'nN'", "axis"},
               options);
  options = {};
  options.segment_column = "phase";
  expect_error("z_nm,F_nN\n1,2\n", "line 1", {"no segment column named 'phase'"}, options);
}

TEST_F(MeasuredCurve, RejectsRowWithWrongNumberOfCells) {
  expect_error("z_nm,F_nN\n1,2\n2,3,4\n", "line 3", {"expected 2 cells", "found 3"});
  expect_error("z_nm F_nN\n1 2\n2\n", "line 3", {"expected 2 cells", "found 1"});
}

TEST_F(MeasuredCurve, RejectsUnknownSegmentValue) {
  expect_error("z_nm,F_nN,segment\n1,0,approach\n2,0,dwell\n", "line 3, column 'segment'",
               {"`dwell`", "approach", "retract"});
}

}  // namespace
