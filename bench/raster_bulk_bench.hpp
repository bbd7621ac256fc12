#pragma once
// raster_bench --split: rasters of a split written to disk, covernet against the devkit
// in the same run (raster_bulk_bench.cpp; usage in raster_bench.cpp).

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace covernet::bench {

int bulk_main(int argc, char** argv);

// ../shared/data: the COVERNET_SHARED_DATA environment variable where set (as the tests
// read it: a build configured without the path can still be pointed at it), else the
// path the build was configured with.
inline std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("COVERNET_SHARED_DATA"); env != nullptr && *env != '\0') return env;
  return COVERNET_SHARED_DATA;
}

// The value after flag argv[i] (i moves on to it); exits with status 2 when there is none.
inline std::string flag_value(int argc, char** argv, int& i) {
  if (i + 1 >= argc) {
    std::fprintf(stderr, "%s needs a value\n", argv[i]);
    std::exit(2);
  }
  return argv[++i];
}

}  // namespace covernet::bench
