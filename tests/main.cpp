// Test entry point: validation layer settings, then GoogleTest.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <memory>

#include "test_support.h"

#ifndef INNERMOUTH_HOST_TESTS
namespace im::test {
vk::Context& ctx() {
  static std::unique_ptr<vk::Context> c = [] {
    vk::ContextOptions o;
    o.validation = vk::Validation::Required;
    return std::make_unique<vk::Context>(o);
  }();
  return *c;
}

const std::filesystem::path& render_dataset() {
  namespace fs = std::filesystem;
  static const fs::path dir = [] {
    const fs::path cli(INNERMOUTH_CLI);
    const auto stamp = fs::last_write_time(cli).time_since_epoch().count();
    const fs::path root = cli.parent_path() / "test-data";
    const fs::path d = root / ("render-ds-" + std::to_string(stamp));
    std::error_code ec;
    if (!fs::is_directory(d, ec)) {
      fs::create_directories(root, ec);
      for (const auto& e : fs::directory_iterator(root, ec))  // older builds' datasets
        if (e.path().filename().string().rfind("render-ds-", 0) == 0 && e.path() != d &&
            e.path().filename().string().find(".partial") == std::string::npos)
          fs::remove_all(e.path(), ec);
      std::string out;
      run_shell(std::string(INNERMOUTH_CLI) + " make-dataset -q --out \"" + d.string() +
                    "\" --mouth-images 40 --subjects 1 --threads 1",
                out);
    }
    return d;
  }();
  return dir;
}
}  // namespace im::test
#endif

int main(int argc, char** argv) {
  // Report every validation message, not only the first 10 of a kind.
  setenv("VK_LAYER_DUPLICATE_MESSAGE_LIMIT", "0", 0);
  setenv("VK_LAYER_ENABLE_MESSAGE_LIMIT", "false", 0);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
