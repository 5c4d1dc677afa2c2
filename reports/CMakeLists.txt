# qcd::reports: Markdown/HTML writers and the gnuplot driver (reads results, computes nothing).
add_library(qcd_reports document.cpp gnuplot.cpp closed_loop_plots.cpp index_page.cpp)
add_library(qcd::reports ALIAS qcd_reports)
target_include_directories(qcd_reports PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(qcd_reports PUBLIC cxx_std_20)
qcd_warnings(qcd_reports)
# Reports link docs/SPEC.md of the tree they were built from.
target_compile_definitions(qcd_reports PRIVATE QCD_DOCS_DIR="${PROJECT_SOURCE_DIR}/docs")
