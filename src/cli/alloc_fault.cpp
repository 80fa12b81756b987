// INNERMOUTH_FAULT=alloc:N (core/fault.h): the CLI's operator new, which
// throws std::bad_alloc at the Nth allocation. Not in a sanitizer build,
// whose runtime provides operator new itself.
#include <cstdlib>
#include <new>

#include "core/fault.h"

#if defined(__SANITIZE_ADDRESS__)
#define INNERMOUTH_NO_ALLOC_FAULT 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define INNERMOUTH_NO_ALLOC_FAULT 1
#endif
#endif

#ifndef INNERMOUTH_NO_ALLOC_FAULT
namespace {
void* allocate(std::size_t n) {
  if (im::fault_now(im::Fault::kAlloc)) throw std::bad_alloc();
  for (;;) {
    if (void* p = std::malloc(n ? n : 1)) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}
void* allocate_aligned(std::size_t n, std::align_val_t a) {
  if (im::fault_now(im::Fault::kAlloc)) throw std::bad_alloc();
  const std::size_t al = static_cast<std::size_t>(a) < sizeof(void*) ? sizeof(void*) : static_cast<std::size_t>(a);
  void* p = nullptr;
  if (posix_memalign(&p, al, n ? n : 1) != 0) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif
