#include "pack/pack.h"

#include "core/fault.h"
#include "core/image.h"

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>
#include <vector>
#include <xxhash.h>

#include "core/error.h"
#include "core/staged_dir.h"

namespace im {
namespace fs = std::filesystem;

const char* pack_kind_name(PackKind k) {
  switch (k) {
    case PackKind::kMouthDb: return "mouth database";
    case PackKind::kTongueDb: return "tongue database";
  }
  return "unknown";
}

namespace {

uint64_t header_sum(const PackHeader& h) { return XXH3_64bits(&h, offsetof(PackHeader, header_checksum)); }
uint64_t extra_fields_sum(const PackHeader& h) {
  return XXH3_64bits(reinterpret_cast<const uint8_t*>(&h) + offsetof(PackHeader, extra_offset),
                     offsetof(PackHeader, extra_fields_checksum) - offsetof(PackHeader, extra_offset));
}

uint64_t round_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

std::string errno_text() { return std::strerror(errno); }

void write_all(int fd, const void* p, size_t n, const std::string& what) {
  const uint8_t* b = static_cast<const uint8_t*>(p);
  while (n > 0) {
    ssize_t w = fault_now(Fault::kWrite) ? (errno = ENOSPC, -1) : ::write(fd, b, std::min<size_t>(n, size_t(1) << 30));
    if (w < 0) {
      if (errno == EINTR) continue;
      throw InputError(where(what, "", "cannot write: " + errno_text()));
    }
    b += w;
    n -= size_t(w);
  }
}

}  // namespace

uint64_t pack_data_checksum(const uint8_t* data, uint64_t bytes) {
  const uint64_t chunks = (bytes + kPackChunk - 1) / kPackChunk;
  std::vector<uint64_t> sums(chunks);
  unsigned nt = std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), 8u));
  nt = unsigned(std::min<uint64_t>(nt, std::max<uint64_t>(chunks, 1)));
  auto work = [&](unsigned t) {
    for (uint64_t c = t; c < chunks; c += nt) {
      const uint64_t off = c * kPackChunk;
      sums[c] = XXH3_64bits(data + off, size_t(std::min(kPackChunk, bytes - off)));
    }
  };
  if (nt <= 1) {
    work(0);
  } else {
    std::vector<std::thread> th;
    for (unsigned t = 0; t < nt; ++t) th.emplace_back(work, t);
    for (auto& x : th) x.join();
  }
  return XXH3_64bits(sums.data(), sums.size() * sizeof(uint64_t));
}

void write_pack(const fs::path& path, PackKind kind, const std::string& manifest, int width, int height, int count,
                const uint8_t* pixels, const PackExtra& extra) {
  const std::string ps = path.string();
  if (width <= 0 || height <= 0 || count <= 0)
    throw InputError(where(ps, "", "cannot pack an empty database"));
  PackHeader h{};
  std::memcpy(h.magic, kPackMagic, 8);
  h.version = kPackVersion;
  h.kind = uint32_t(kind);
  h.width = uint32_t(width);
  h.height = uint32_t(height);
  h.count = uint32_t(count);
  h.channels = 4;
  h.manifest_offset = sizeof(PackHeader);
  h.manifest_bytes = manifest.size();
  h.data_offset = round_up(h.manifest_offset + h.manifest_bytes, kPackAlign);
  h.data_bytes = uint64_t(width) * uint64_t(height) * 4 * uint64_t(count);
  h.manifest_checksum = XXH3_64bits(manifest.data(), manifest.size());
  h.data_checksum = pack_data_checksum(pixels, h.data_bytes);
  h.header_checksum = header_sum(h);
  if (extra.bytes > 0) {
    h.extra_offset = round_up(h.data_offset + h.data_bytes, kPackAlign);
    h.extra_bytes = extra.bytes;
    h.extra_checksum = pack_data_checksum(static_cast<const uint8_t*>(extra.data), extra.bytes);
    h.extra_kind = extra.kind;
    h.extra_version = extra.version;
    h.extra_fields_checksum = extra_fields_sum(h);
  }

  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  remove_stale_leftovers(path.has_parent_path() ? path.parent_path() : fs::path("."), path.filename().string() + ".");
  const fs::path tmp = fs::path(ps + ".tmp-" + std::to_string(::getpid()));
  const std::string ts = tmp.string();
  int fd = ::open(ts.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(where(ps, "", "cannot create file: " + errno_text()));
  try {
    write_all(fd, &h, sizeof h, ps);
    write_all(fd, manifest.data(), manifest.size(), ps);
    std::vector<uint8_t> pad(size_t(h.data_offset - h.manifest_offset - h.manifest_bytes), 0);
    write_all(fd, pad.data(), pad.size(), ps);
    write_all(fd, pixels, size_t(h.data_bytes), ps);
    if (h.extra_bytes > 0) {
      pad.assign(size_t(h.extra_offset - h.data_offset - h.data_bytes), 0);
      write_all(fd, pad.data(), pad.size(), ps);
      write_all(fd, extra.data, size_t(h.extra_bytes), ps);
    }
    if (::fsync(fd) != 0) throw InputError(where(ps, "", "cannot flush: " + errno_text()));
  } catch (...) {
    ::close(fd);
    fs::remove(tmp, ec);
    throw;
  }
  if (::close(fd) != 0) {
    fs::remove(tmp, ec);
    throw InputError(where(ps, "", "cannot close: " + errno_text()));
  }
  if (fault_now(Fault::kRename)) ec = std::make_error_code(std::errc::io_error);
  else fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError(where(ps, "", "cannot rename the finished file into place: " + ec.message()));
  }
}

Pack::~Pack() {
  if (base_) ::munmap(const_cast<uint8_t*>(base_), size_);
}

std::string Pack::manifest() const {
  return std::string(reinterpret_cast<const char*>(base_ + h_.manifest_offset), size_t(h_.manifest_bytes));
}

std::shared_ptr<const Pack> Pack::open_any(const fs::path& path) {
  const std::string ps = path.string();
  int fd = ::open(ps.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(where(ps, "", errno == ENOENT ? "no such file" : "cannot open: " + errno_text()));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(where(ps, "", "not a regular file (expected a pack written by `innermouth db pack`)"));
  }
  const size_t size = size_t(st.st_size);
  if (size < sizeof(PackHeader)) {
    ::close(fd);
    throw InputError(where(ps, "header", "file is " + std::to_string(size) +
                                             " bytes, shorter than a pack header (256 bytes); not an innermouth pack"));
  }
  // MAP_POPULATE reads the whole file in one go, which is what the checksum
  // and the device upload will do anyway, without a fault per page.
  void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) throw InputError(where(ps, "", "cannot map file: " + errno_text()));
  std::shared_ptr<Pack> p(new Pack());
  p->path_ = path;
  p->base_ = static_cast<const uint8_t*>(m);
  p->size_ = size;
  std::memcpy(&p->h_, m, sizeof(PackHeader));
  const PackHeader& h = p->h_;
  if (std::memcmp(h.magic, kPackMagic, 8) != 0)
    throw InputError(where(ps, "header.magic", "not an innermouth pack (expected the bytes \"IMPACK\\r\\n\")"));
  if (h.version != kPackVersion)
    throw InputError(where(ps, "header.version", "pack format version " + std::to_string(h.version) +
                                                     ", this build reads version " + std::to_string(kPackVersion) +
                                                     "; re-create it with `innermouth db pack`"));
  if (header_sum(h) != h.header_checksum)
    throw InputError(where(ps, "header.checksum", "header checksum mismatch (the file is damaged)"));
  if (h.kind != uint32_t(PackKind::kMouthDb) && h.kind != uint32_t(PackKind::kTongueDb))
    throw InputError(where(ps, "header.kind", "unknown database kind " + std::to_string(h.kind)));
  if (h.channels != 4 || h.width == 0 || h.height == 0 || h.count == 0)
    throw InputError(where(ps, "header", "expected 4 channels and non-zero width, height and count"));
  // Sizes a database can have (read_image's side limit; at most 2^24
  // images), so that the products below cannot wrap.
  if (h.width > uint32_t(kMaxImageSide) || h.height > uint32_t(kMaxImageSide) || h.count > (uint32_t(1) << 24))
    throw InputError(where(ps, "header", "images of " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                                             ", " + std::to_string(h.count) + " of them: expected at most " +
                                             std::to_string(kMaxImageSide) + " a side and 16777216 images"));
  // Every byte is under a checksum or must be zero: the reserved end of the
  // header, the padding before the data (and before the extra section), and
  // nothing after the last section.
  for (size_t i = offsetof(PackHeader, reserved); i < sizeof(PackHeader); ++i)
    if (p->base_[i] != 0)
      throw InputError(where(ps, "header.reserved", "byte " + std::to_string(i) +
                                                        " of the header is not zero (the file is damaged)"));
  const uint64_t expect_data = uint64_t(h.width) * h.height * 4 * h.count;
  if (h.data_bytes != expect_data)
    throw InputError(where(ps, "header.data_bytes", "expected " + std::to_string(expect_data) + " bytes for " +
                                                        std::to_string(h.count) + " images of " +
                                                        std::to_string(h.width) + "x" + std::to_string(h.height) +
                                                        ", header says " + std::to_string(h.data_bytes)));
  if (h.manifest_offset < sizeof(PackHeader) || h.manifest_offset > size || h.manifest_bytes > size - h.manifest_offset ||
      h.data_offset % kPackAlign != 0 || h.data_offset < h.manifest_offset + h.manifest_bytes)
    throw InputError(where(ps, "header", "manifest or data offsets are inconsistent"));
  if (h.data_offset > size || h.data_bytes > size - h.data_offset)
    throw InputError(where(ps, "data", "file is truncated: " + std::to_string(size) + " bytes, expected " +
                                           std::to_string(h.data_offset + h.data_bytes)));
  const auto zero = [&](uint64_t from, uint64_t to, const char* field, const char* what) {
    for (uint64_t i = from; i < to; ++i)
      if (p->base_[i] != 0)
        throw InputError(where(ps, field, std::string("byte ") + std::to_string(i) + " " + what +
                                              " is not zero (the file is damaged)"));
  };
  zero(h.manifest_offset + h.manifest_bytes, h.data_offset, "data_offset", "in the padding before the image data");
  if (XXH3_64bits(p->base_ + h.manifest_offset, size_t(h.manifest_bytes)) != h.manifest_checksum)
    throw InputError(where(ps, "manifest.checksum", "manifest checksum mismatch (the file is damaged)"));
  if (pack_data_checksum(p->base_ + h.data_offset, h.data_bytes) != h.data_checksum)
    throw InputError(where(ps, "data.checksum", "image data checksum mismatch (the file is damaged)"));
  const bool any_extra = h.extra_offset || h.extra_bytes || h.extra_checksum || h.extra_kind || h.extra_version ||
                         h.extra_fields_checksum;
  if (any_extra) {
    if (extra_fields_sum(h) != h.extra_fields_checksum)
      throw InputError(where(ps, "header.extra", "extra-section fields checksum mismatch (the file is damaged)"));
    if (h.extra_offset % kPackAlign != 0 || h.extra_offset < h.data_offset + h.data_bytes || h.extra_offset > size ||
        h.extra_bytes > size - h.extra_offset)
      throw InputError(where(ps, "extra", "extra section outside the file (truncated?)"));
    zero(h.data_offset + h.data_bytes, h.extra_offset, "extra_offset", "in the padding before the extra section");
    if (pack_data_checksum(p->base_ + h.extra_offset, h.extra_bytes) != h.extra_checksum)
      throw InputError(where(ps, "extra.checksum", "extra section checksum mismatch (the file is damaged)"));
  }
  const uint64_t end = any_extra ? h.extra_offset + h.extra_bytes : h.data_offset + h.data_bytes;
  if (size != end)
    throw InputError(where(ps, "", "file is " + std::to_string(size) + " bytes, its last section ends at byte " +
                                       std::to_string(end) + " (trailing bytes; the file is damaged)"));
  return p;
}

PackExtra peek_pack_extra(const fs::path& path) {
  PackExtra e;
  PackHeader h{};
  int fd = ::open(path.string().c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return e;
  const ssize_t n = ::read(fd, &h, sizeof h);
  ::close(fd);
  if (n != ssize_t(sizeof h) || std::memcmp(h.magic, kPackMagic, 8) != 0 || extra_fields_sum(h) != h.extra_fields_checksum)
    return e;
  e.kind = h.extra_kind;
  e.version = h.extra_version;
  e.bytes = h.extra_bytes;
  return e;
}

PackExtra Pack::extra() const {
  PackExtra e;
  if (h_.extra_bytes == 0) return e;
  e.kind = h_.extra_kind;
  e.version = h_.extra_version;
  e.data = base_ + h_.extra_offset;
  e.bytes = h_.extra_bytes;
  return e;
}

std::string Pack::mismatch(size_t count, int width, int height) const {
  if (count == h_.count && uint32_t(width) == h_.width && uint32_t(height) == h_.height) return {};
  return "the stored manifest lists " + std::to_string(count) + " images of " + std::to_string(width) + "x" +
         std::to_string(height) + ", the data holds " + std::to_string(h_.count) + " of " + std::to_string(h_.width) +
         "x" + std::to_string(h_.height);
}

std::shared_ptr<const Pack> Pack::open(const fs::path& path, PackKind expect) {
  auto p = open_any(path);
  if (p->kind() != expect)
    throw InputError(where(path.string(), "header.kind",
                           std::string("this pack holds a ") + pack_kind_name(p->kind()) + ", expected a " +
                               pack_kind_name(expect)));
  return p;
}

}  // namespace im
