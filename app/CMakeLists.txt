# app/: no widgets. The experiment engine, partners, control loop, storage,
# CSV, statistics and the executables cotilt-run and cotilt-bench.
find_package(Boost 1.74 REQUIRED)

# Sources of cotilt_app, listed explicitly; append yours to the list.
set(COTILT_APP_SOURCES
  src/records.cpp
  src/protocol.cpp
  src/schema.cpp
  src/study_database.cpp
  src/recorder.cpp
  src/csv_export.cpp
  src/statistics.cpp
)
set(COTILT_APP_HEADERS
  include/cotilt/app/records.h
  include/cotilt/app/protocol.h
  include/cotilt/app/schema.h
  include/cotilt/app/study_database.h
  include/cotilt/app/recorder.h
  include/cotilt/app/csv_export.h
  include/cotilt/app/statistics.h
)

add_library(cotilt_app STATIC ${COTILT_APP_SOURCES} ${COTILT_APP_HEADERS})
target_include_directories(cotilt_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cotilt_app
  PUBLIC Qt6::Core Qt6::Sql Qt6::Concurrent Boost::headers
)
# Written into each study database's meta table.
target_compile_definitions(cotilt_app PRIVATE COTILT_VERSION="${PROJECT_VERSION}")

add_subdirectory(bench)
