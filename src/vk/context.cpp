#include "vk/context.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "vk/check.h"

namespace im::vk {

const char* result_name(VkResult r) {
  switch (r) {
#define C(x) case x: return #x;
    C(VK_SUCCESS) C(VK_NOT_READY) C(VK_TIMEOUT) C(VK_INCOMPLETE) C(VK_ERROR_OUT_OF_HOST_MEMORY)
    C(VK_ERROR_OUT_OF_DEVICE_MEMORY) C(VK_ERROR_INITIALIZATION_FAILED) C(VK_ERROR_DEVICE_LOST)
    C(VK_ERROR_MEMORY_MAP_FAILED) C(VK_ERROR_LAYER_NOT_PRESENT) C(VK_ERROR_EXTENSION_NOT_PRESENT)
    C(VK_ERROR_FEATURE_NOT_PRESENT) C(VK_ERROR_INCOMPATIBLE_DRIVER) C(VK_ERROR_TOO_MANY_OBJECTS)
    C(VK_ERROR_FORMAT_NOT_SUPPORTED) C(VK_ERROR_FRAGMENTED_POOL) C(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef C
    default: return "VK_ERROR_(unknown)";
  }
}

void throw_vk(VkResult r, const char* call, const char* file, int line) {
  throw VulkanError(std::string("Vulkan: ") + call + " failed with " + result_name(r) + " (" + file + ":" +
                    std::to_string(line) + ")");
}

struct Context::MessengerState {
  std::shared_ptr<std::atomic<int>> errors;
  std::shared_ptr<std::string> last;
  std::mutex mu;
  bool quiet;
};

static VKAPI_ATTR VkBool32 VKAPI_CALL debug_cb(VkDebugUtilsMessageSeverityFlagBitsEXT sev,
                                               VkDebugUtilsMessageTypeFlagsEXT,
                                               const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* st = static_cast<Context::MessengerState*>(user);
  if (sev & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    st->errors->fetch_add(1);
    std::lock_guard<std::mutex> lk(st->mu);
    *st->last = data->pMessage ? data->pMessage : "";
    if (!st->quiet) std::fprintf(stderr, "[vulkan validation error] %s\n", st->last->c_str());
  } else if ((sev & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) && !st->quiet) {
    std::fprintf(stderr, "[vulkan validation warning] %s\n", data->pMessage ? data->pMessage : "");
  }
  return VK_FALSE;
}

static bool has_layer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> v(n);
  vkEnumerateInstanceLayerProperties(&n, v.data());
  for (auto& l : v)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

static bool has_instance_ext(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceExtensionProperties(nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> v(n);
  vkEnumerateInstanceExtensionProperties(nullptr, &n, v.data());
  for (auto& e : v)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  // The validation layer provides debug utils itself.
  vkEnumerateInstanceExtensionProperties("VK_LAYER_KHRONOS_validation", &n, nullptr);
  v.resize(n);
  vkEnumerateInstanceExtensionProperties("VK_LAYER_KHRONOS_validation", &n, v.data());
  for (auto& e : v)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

static Handle<VkInstance> make_instance(bool validation, bool debug_utils) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "innermouth";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, exts;
  if (validation) layers.push_back("VK_LAYER_KHRONOS_validation");
  if (debug_utils) exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  bool portability = has_instance_ext(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
  if (portability) exts.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  if (portability) ci.flags |= VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR;
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = uint32_t(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = uint32_t(exts.size());
  ci.ppEnabledExtensionNames = exts.data();
  VkInstance inst = VK_NULL_HANDLE;
  VkResult r = vkCreateInstance(&ci, nullptr, &inst);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw VulkanError("Vulkan: no Vulkan driver found (install mesa-vulkan-drivers for lavapipe)");
  IM_VK_CHECK(r);
  return Handle<VkInstance>(inst);
}

static const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

static int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

DeviceFit check_device(const VkPhysicalDeviceProperties& p, const std::vector<VkQueueFamilyProperties>& q) {
  const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
  int both = -1, timed = -1;
  for (size_t i = 0; i < q.size(); ++i)
    if ((q[i].queueFlags & need) == need && q[i].queueCount > 0) {
      if (both < 0) both = int(i);
      if (timed < 0 && q[i].timestampValidBits != 0) timed = int(i);
    }
  std::vector<std::string> lacks;
  if (p.apiVersion < VK_API_VERSION_1_1)
    lacks.push_back("Vulkan >= 1.1 (has " + std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." +
                    std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + ")");
  if (both < 0)
    lacks.push_back("a queue family with graphics and compute");
  else if (timed < 0 || p.limits.timestampPeriod <= 0.0f)
    lacks.push_back("timestamps on its graphics+compute queue");
  DeviceFit fit;
  for (const std::string& l : lacks) fit.missing += (fit.missing.empty() ? "" : ", ") + l;
  if (fit.missing.empty()) fit.queue_family = timed;
  return fit;
}

static DeviceFit check_device(VkPhysicalDevice pd) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(pd, &p);
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> q(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, q.data());
  return check_device(p, q);
}

static std::vector<VkPhysicalDevice> physical_devices(VkInstance inst) {
  uint32_t n = 0;
  IM_VK_CHECK(vkEnumeratePhysicalDevices(inst, &n, nullptr));
  std::vector<VkPhysicalDevice> v(n);
  IM_VK_CHECK(vkEnumeratePhysicalDevices(inst, &n, v.data()));
  return v;
}

static DeviceInfo describe(VkPhysicalDevice pd, uint32_t index) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(pd, &p);
  const DeviceFit fit = check_device(pd);
  DeviceInfo d{index, p.deviceName, type_name(p.deviceType), p.apiVersion, "", fit.usable(), fit.missing};
  if (p.apiVersion >= VK_API_VERSION_1_2) {
    VkPhysicalDeviceVulkan12Properties p12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_PROPERTIES};
    VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    p2.pNext = &p12;
    vkGetPhysicalDeviceProperties2(pd, &p2);
    d.driver = std::string(p12.driverName) + " " + p12.driverInfo;
  }
  return d;
}

std::vector<DeviceInfo> list_devices() {
  const Handle<VkInstance> inst = make_instance(false, false);
  std::vector<DeviceInfo> out;
  auto pds = physical_devices(inst.get());
  for (uint32_t i = 0; i < pds.size(); ++i) out.push_back(describe(pds[i], i));
  return out;
}

static std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Context::Context(const ContextOptions& opt_in)
    : errors_(std::make_shared<std::atomic<int>>(0)), last_error_(std::make_shared<std::string>()) {
  ContextOptions opt = opt_in;
  if (opt.device.empty())
    if (const char* e = std::getenv("INNERMOUTH_DEVICE")) opt.device = e;
  bool layer = opt.validation != Validation::Off && has_layer("VK_LAYER_KHRONOS_validation");
  if (opt.validation == Validation::Required && !layer)
    throw VulkanError(
        "Vulkan: VK_LAYER_KHRONOS_validation is required but not installed (apt-get install vulkan-validationlayers)");
  validation_ = layer;
  bool debug_utils = layer && has_instance_ext(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  if (opt.validation == Validation::Required && !debug_utils)
    throw VulkanError("Vulkan: VK_EXT_debug_utils is required with validation but not available");
  instance_ = make_instance(layer, debug_utils);
  if (debug_utils) {
    msg_ = std::make_unique<MessengerState>();
    msg_->errors = errors_;
    msg_->last = last_error_;
    msg_->quiet = opt.quiet;
    VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
    mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mi.pfnUserCallback = debug_cb;
    mi.pUserData = msg_.get();
    auto fn = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_.get(), "vkCreateDebugUtilsMessengerEXT"));
    if (!fn) throw VulkanError("Vulkan: vkCreateDebugUtilsMessengerEXT not found");
    VkDebugUtilsMessengerEXT m = VK_NULL_HANDLE;
    IM_VK_CHECK(fn(instance_.get(), &mi, nullptr, &m));
    messenger_ = Handle<VkDebugUtilsMessengerEXT>(instance_.get(), m);
  }

  auto pds = physical_devices(instance_.get());
  if (pds.empty()) throw VulkanError("Vulkan: no physical device (install mesa-vulkan-drivers for lavapipe)");
  // Every device with what it lacks: "NAME" or "NAME (lacks ...)".
  std::vector<DeviceInfo> infos;
  std::string devices;
  for (uint32_t i = 0; i < pds.size(); ++i) {
    infos.push_back(describe(pds[i], i));
    const DeviceInfo& d = infos.back();
    devices += (devices.empty() ? "" : ", ") + d.name + (d.usable ? "" : " (lacks " + d.missing + ")");
  }
  int chosen = -1;
  if (!opt.device.empty()) {
    char* end = nullptr;
    long idx = std::strtol(opt.device.c_str(), &end, 10);
    bool numeric = end && *end == 0;
    std::string matched;  // matching devices that lack something
    for (const DeviceInfo& d : infos) {
      bool match = numeric ? long(d.index) == idx : lower(d.name).find(lower(opt.device)) != std::string::npos;
      if (!match) continue;
      if (d.usable) { chosen = int(d.index); break; }
      matched += (matched.empty() ? "" : "; ") + d.name + " lacks " + d.missing;
    }
    if (chosen < 0 && !matched.empty())
      throw VulkanError("--device: '" + opt.device + "' matches no usable device: " + matched);
    if (chosen < 0) throw VulkanError("--device: no device matches '" + opt.device + "' (have: " + devices + ")");
  } else {
    // Discrete before integrated before virtual before CPU (lavapipe).
    int best_rank = 99;
    for (const DeviceInfo& d : infos) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(pds[d.index], &p);
      const int rank = type_rank(p.deviceType);
      if (d.usable && rank < best_rank) { best_rank = rank; chosen = int(d.index); }
    }
    if (chosen < 0) throw VulkanError("Vulkan: no usable device (have: " + devices + ")");
  }
  phys_ = pds[size_t(chosen)];
  vkGetPhysicalDeviceProperties(phys_, &props_);
  vkGetPhysicalDeviceMemoryProperties(phys_, &mem_);
  family_ = uint32_t(check_device(phys_).queue_family);

  float prio = 1.0f;
  VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qi.queueFamilyIndex = family_;
  qi.queueCount = 1;
  qi.pQueuePriorities = &prio;
  VkPhysicalDeviceFeatures feats{};
  VkPhysicalDeviceFeatures have{};
  vkGetPhysicalDeviceFeatures(phys_, &have);
  feats.shaderInt64 = have.shaderInt64;
  VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  di.queueCreateInfoCount = 1;
  di.pQueueCreateInfos = &qi;
  di.pEnabledFeatures = &feats;
  VkDevice device = VK_NULL_HANDLE;
  IM_VK_CHECK(vkCreateDevice(phys_, &di, nullptr, &device));
  device_ = Handle<VkDevice>(device);
  vkGetDeviceQueue(device, family_, 0, &queue_);
}

Context::~Context() = default;

uint32_t Context::memory_type(uint32_t bits, VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred) const {
  for (int pass = 0; pass < 2; ++pass) {
    VkMemoryPropertyFlags want = required | (pass == 0 ? preferred : 0);
    for (uint32_t i = 0; i < mem_.memoryTypeCount; ++i)
      if ((bits & (1u << i)) && (mem_.memoryTypes[i].propertyFlags & want) == want) return i;
  }
  throw VulkanError("Vulkan: no memory type with the required properties");
}

}  // namespace im::vk
