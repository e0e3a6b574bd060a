#pragma once
// The instrument files of ../shared/data/afm/instruments/ (its README.md says
// what afmformats asserts for each) and the hand-made ones of this folder.
#include <string>

namespace sootfit::test {

inline std::string instrument_file(const std::string& name) {
  return std::string(SOOTFIT_SHARED_DATA_DIR) + "/afm/instruments/" + name;
}

inline std::string instrument_test_file(const std::string& name) {
  return std::string(SOOTFIT_SOURCE_DIR) + "/tests/io/instrument/data/" + name;
}

inline const std::string kSpot3 = "fmt-jpk-fd_spot3-0192.jpk-force";
inline const std::string kJpkCalibration = "fmt-jpk-cl_calibration_force-save-2015.02.04-11.25.21.294.jpk-force";
inline const std::string kJpkMap = "fmt-jpk-fd_map0d_extracted.jpk-force-map";
inline const std::string kIgor = "fmt-igor-fd_U3_3_p10004.ibw";
inline const std::string kNtmdt = "fmt-ntmdt-txt-fd_2015_01_17_gel4-0,1_mQ_adh_6B_Curve_DFL_Height_51.txt";
inline const std::string kWorkshopForce = "fmt-afm-workshop-fd_single_2020-02-14_13.41.25.csv";
inline const std::string kWorkshopVolts = "fmt-afm-workshop-fd_single_2018-08-01_13.06.09.csv";

}  // namespace sootfit::test
