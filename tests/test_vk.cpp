// The Vulkan layer itself: the validation layer is live (a bad call is
// counted, so VkTest's check can fail), device listing, RAII moves, the
// recorder's upload/fill/download round trip and timestamps.
#include <gtest/gtest.h>

#include <cstring>

#include "test_support.h"
#include "vk/check.h"
#include "vk/context.h"
#include "vk/recorder.h"
#include "vk/resources.h"

namespace im {
namespace {

TEST(VkLayer, ValidationLayerCatchesABadCall) {
  vk::ContextOptions o;
  o.validation = vk::Validation::Required;
  o.quiet = true;
  vk::Context c(o);
  ASSERT_TRUE(c.validation_enabled());
  for (int i = 0; i < 12; ++i) {  // more than the layer's default duplicate limit (10)
    VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = 0;  // VUID-VkBufferCreateInfo-size-00912
    bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer b = VK_NULL_HANDLE;
    vkCreateBuffer(c.device(), &bi, nullptr, &b);
    if (b) vkDestroyBuffer(c.device(), b, nullptr);
  }
  EXPECT_EQ(c.validation_errors(), 12) << "every error must be reported (duplicate_message_limit 0)";
  EXPECT_NE(c.last_validation_error().find("size"), std::string::npos);
}

TEST(VkLayer, ListsAUsableDevice) {
  auto devs = vk::list_devices();
  ASSERT_FALSE(devs.empty());
  bool usable = false;
  for (const auto& d : devs) usable |= d.usable;
  EXPECT_TRUE(usable);
}

TEST(VkLayer, UnknownDeviceNameIsAClearError) {
  vk::ContextOptions o;
  o.device = "no-such-device-xyz";
  try {
    vk::Context c(o);
    FAIL() << "expected VulkanError";
  } catch (const vk::VulkanError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-device-xyz"), std::string::npos);
  }
}

// The selection predicate on hand-made devices: each lacking device is
// refused with the need it lacks named; a suitable one gets the family that
// has graphics, compute and timestamps.
TEST(VkDeviceSelection, NamesTheNeedADeviceLacks) {
  VkPhysicalDeviceProperties p{};
  p.apiVersion = VK_API_VERSION_1_2;
  p.limits.timestampPeriod = 1.0f;
  auto family = [](VkQueueFlags flags, uint32_t timestamp_bits) {
    VkQueueFamilyProperties q{};
    q.queueFlags = flags;
    q.queueCount = 1;
    q.timestampValidBits = timestamp_bits;
    return q;
  };
  const VkQueueFlags gc = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;

  const vk::DeviceFit good =
      vk::check_device(p, {family(VK_QUEUE_TRANSFER_BIT, 64), family(gc, 0), family(gc | VK_QUEUE_TRANSFER_BIT, 64)});
  EXPECT_TRUE(good.usable());
  EXPECT_EQ(good.missing, "");
  EXPECT_EQ(good.queue_family, 2) << "the first family with graphics, compute and timestamps";

  const vk::DeviceFit compute_only = vk::check_device(p, {family(VK_QUEUE_COMPUTE_BIT, 64), family(VK_QUEUE_GRAPHICS_BIT, 64)});
  EXPECT_FALSE(compute_only.usable());
  EXPECT_EQ(compute_only.queue_family, -1);
  EXPECT_NE(compute_only.missing.find("graphics and compute"), std::string::npos) << compute_only.missing;

  const vk::DeviceFit untimed = vk::check_device(p, {family(gc, 0)});
  EXPECT_FALSE(untimed.usable());
  EXPECT_NE(untimed.missing.find("timestamps"), std::string::npos) << untimed.missing;
  EXPECT_EQ(untimed.missing.find("graphics and compute"), std::string::npos) << untimed.missing;

  VkPhysicalDeviceProperties old = p;
  old.apiVersion = VK_API_VERSION_1_0;
  const vk::DeviceFit v10 = vk::check_device(old, {});
  EXPECT_NE(v10.missing.find("Vulkan >= 1.1 (has 1.0)"), std::string::npos) << v10.missing;
  EXPECT_NE(v10.missing.find("graphics and compute"), std::string::npos) << "every lacking need is named";
}

TEST(VkDeviceSelection, ListedDevicesSayWhatTheyLack) {
  for (const vk::DeviceInfo& d : vk::list_devices()) EXPECT_EQ(d.usable, d.missing.empty()) << d.name << ": " << d.missing;
}

class VkRecorderTest : public test::VkTest {};

TEST_F(VkRecorderTest, UploadFillDownloadAndTimestamps) {
  auto& c = test::ctx();
  const size_t n = 1000003;  // awkward size
  std::vector<uint8_t> src(n), dst(n, 0), filled(64, 0);
  for (size_t i = 0; i < n; ++i) src[i] = uint8_t(i * 7 + 3);
  vk::Buffer a(c, n, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Buffer moved = std::move(a);  // move-only RAII: the handle travels
  EXPECT_FALSE(bool(a));
  ASSERT_TRUE(bool(moved));
  vk::Buffer f(c, 64, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  vk::Recorder rec(c);
  rec.timestamp("upload");
  rec.upload(moved, src.data(), n);
  rec.fill(f, 0xA5A5A5A5u);
  rec.timestamp("download");
  rec.download(moved, dst.data(), n);
  rec.download(f, filled.data(), 64);
  rec.submit();
  EXPECT_EQ(src, dst);
  for (uint8_t b : filled) ASSERT_EQ(b, 0xA5);
  ASSERT_EQ(rec.stages().size(), 2u);
  EXPECT_EQ(rec.stages()[0].label, "upload");
  EXPECT_GE(rec.stages()[0].ms, 0.0);
  EXPECT_GE(rec.gpu_ms_total(), 0.0);
  // The recorder is reusable after submit.
  std::fill(dst.begin(), dst.end(), 0);
  rec.download(moved, dst.data(), n);
  rec.submit();
  EXPECT_EQ(src, dst);
}

}  // namespace
}  // namespace im
