// Test entry point: validation layer settings, then GoogleTest.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>

#include "test_support.h"

namespace im::test {
vk::Context& ctx() {
  static std::unique_ptr<vk::Context> c = [] {
    vk::ContextOptions o;
    o.validation = vk::Validation::Required;
    return std::make_unique<vk::Context>(o);
  }();
  return *c;
}
}  // namespace im::test

int main(int argc, char** argv) {
  // Report every validation message, not only the first 10 of a kind.
  setenv("VK_LAYER_DUPLICATE_MESSAGE_LIMIT", "0", 0);
  setenv("VK_LAYER_ENABLE_MESSAGE_LIMIT", "false", 0);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
