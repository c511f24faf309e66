# sintonia_tuner_report: a job's report folder (report.json, report.md, PLplot PNGs). Not pure:
# file I/O and PLplot (Debian libplplot-dev with the pngcairo driver, plplot-driver-cairo).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)

add_library(sintonia_tuner_report STATIC src/report_writer.cc)
target_include_directories(sintonia_tuner_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_tuner_report PUBLIC sintonia_tuner_job PRIVATE PkgConfig::PLPLOT sintonia_json sintonia_text
                      sintonia_gain_text)
sintonia_strict(sintonia_tuner_report)

sintonia_gtest(tuner_report_test unit test/report_test.cc test/quad_report_test.cc)
target_link_libraries(tuner_report_test PRIVATE sintonia_tuner_report sintonia_vrft_sim protobuf::libprotobuf)
