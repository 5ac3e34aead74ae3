# nsfg::results — record schema, JSON I/O, tables. Needs only nlohmann-json.
add_library(nsfg_results INTERFACE)
add_library(nsfg::results ALIAS nsfg_results)
target_link_libraries(nsfg_results INTERFACE nlohmann_json::nlohmann_json)
