// Headless Vulkan: instance, optional Khronos validation, device selection and
// one queue that does graphics, compute and transfer with timestamps.
// lavapipe is found with no configuration; --device NAME (or
// INNERMOUTH_DEVICE) picks another.
#pragma once
#include <vulkan/vulkan.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "vk/handle.h"

namespace im::vk {

enum class Validation {
  Off,       // no layer
  IfPresent, // enable VK_LAYER_KHRONOS_validation when installed
  Required,  // fail (throw) when the layer is missing; what the tests use
};

struct ContextOptions {
  std::string device;  // substring of the device name (case-insensitive) or an index; empty = best
  Validation validation = Validation::Off;
  bool quiet = false;  // do not print validation messages to stderr (they are still counted)
};

// What a device must have, as vk-bootstrap's selector states it: Vulkan
// >= 1.1, a queue family with graphics AND compute (the raster pass and the
// kernels share one queue), and timestamps on that family (the Recorder's
// stages and Frame::gpu_ms). check_device() is the whole predicate; it reads
// only what is passed, so it can be tried on hand-made properties.
struct DeviceFit {
  int queue_family = -1;  // the family to use; -1 when the device is unusable
  std::string missing;    // "" when usable, else every need it lacks, e.g. "timestamps on its graphics+compute queue"
  bool usable() const { return missing.empty(); }
};
DeviceFit check_device(const VkPhysicalDeviceProperties& props, const std::vector<VkQueueFamilyProperties>& families);

struct DeviceInfo {
  uint32_t index;
  std::string name;
  std::string type;  // "discrete", "integrated", "virtual", "cpu", "other"
  uint32_t api_version;
  std::string driver;  // driver name/info when available
  bool usable;         // meets every need of check_device()
  std::string missing;  // the needs it lacks ("" when usable)
};

// Lists every physical device (used by `innermouth devices`).
std::vector<DeviceInfo> list_devices();

class Context {
 public:
  explicit Context(const ContextOptions& opt = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_.get(); }
  VkPhysicalDevice physical() const { return phys_; }
  VkDevice device() const { return device_.get(); }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return family_; }
  const VkPhysicalDeviceProperties& props() const { return props_; }
  const VkPhysicalDeviceMemoryProperties& memory() const { return mem_; }
  std::string device_name() const { return props_.deviceName; }
  bool is_cpu() const { return props_.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU; }
  bool validation_enabled() const { return validation_; }
  // Number of validation messages of severity error seen so far.
  int validation_errors() const { return errors_->load(); }
  const std::string& last_validation_error() const { return *last_error_; }

  // Memory type index with all of `required` (and preferably `preferred`)
  // properties among `type_bits`; throws VulkanError when none.
  uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred) const;

 public:
  struct MessengerState;

 private:
  // Destroyed bottom up: the device, the messenger, the instance, then the
  // messenger's state.
  std::shared_ptr<std::atomic<int>> errors_;
  std::shared_ptr<std::string> last_error_;
  std::unique_ptr<MessengerState> msg_;
  Handle<VkInstance> instance_;
  Handle<VkDebugUtilsMessengerEXT> messenger_;
  Handle<VkDevice> device_;
  VkPhysicalDevice phys_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t family_ = 0;
  VkPhysicalDeviceProperties props_{};
  VkPhysicalDeviceMemoryProperties mem_{};
  bool validation_ = false;
};

}  // namespace im::vk
