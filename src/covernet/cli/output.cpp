#include "covernet/cli/output.hpp"

#include <iostream>

#include "covernet/core/error.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::cli {

void print_summary(const nlohmann::json& summary) {
  std::cout << summary.dump() << std::endl;
}

void check_output_path(const std::filesystem::path& path, const std::string& flag) {
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(parent)) {
    throw InputError(located(path.string(), flag + ": folder " + parent.string() +
                                                " does not exist"));
  }
  if (std::filesystem::is_directory(path)) {
    throw InputError(located(path.string(), flag + ": is a folder, expected a file name"));
  }
}

void check_pictures_available(const std::string& flag) {
  if (viz::pictures_available()) return;
  throw InputError(flag + ": " + viz::kNoPicturesReason + "; leave out " + flag + " or rebuild with libcairo2-dev");
}

}  // namespace covernet::cli
