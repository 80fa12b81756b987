// Packed databases (src/pack/pack.h): the header, the stored manifest and
// the data. An input of even size is "sealed" first: the harness writes the
// checksums its bytes would have, so the fuzzer gets past them to the
// manifest and the sizes; an odd-sized input is taken as it is, so the
// checksum refusals are exercised too. Its kind picks the loader.
#include <xxhash.h>

#include <cstring>
#include <vector>

#include "fuzz_util.h"
#include "mouthdb/mouth_db.h"
#include "pack/pack.h"
#include "tonguedb/tongue_db.h"

namespace {

bool in_file(uint64_t off, uint64_t bytes, size_t size) { return off <= size && bytes <= size - off; }

void seal(std::vector<uint8_t>& b) {
  if (b.size() < sizeof(im::PackHeader)) return;
  im::PackHeader h;
  std::memcpy(&h, b.data(), sizeof h);
  if (in_file(h.manifest_offset, h.manifest_bytes, b.size()))
    h.manifest_checksum = XXH3_64bits(b.data() + h.manifest_offset, size_t(h.manifest_bytes));
  if (in_file(h.data_offset, h.data_bytes, b.size()))
    h.data_checksum = im::pack_data_checksum(b.data() + h.data_offset, h.data_bytes);
  if (h.extra_offset && in_file(h.extra_offset, h.extra_bytes, b.size()))
    h.extra_checksum = im::pack_data_checksum(b.data() + h.extra_offset, h.extra_bytes);
  const auto* base = reinterpret_cast<const uint8_t*>(&h);
  if (h.extra_offset || h.extra_bytes || h.extra_checksum || h.extra_kind || h.extra_version)
    h.extra_fields_checksum = XXH3_64bits(base + offsetof(im::PackHeader, extra_offset),
                                          offsetof(im::PackHeader, extra_fields_checksum) -
                                              offsetof(im::PackHeader, extra_offset));
  h.header_checksum = XXH3_64bits(&h, offsetof(im::PackHeader, header_checksum));
  std::memcpy(b.data(), &h, sizeof h);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> b(data, data + size);
  if (size % 2 == 0) seal(b);
  const auto path = im::fuzz::write_file("in.pack", b.data(), b.size());
  uint32_t kind = 0;
  if (size >= 16) std::memcpy(&kind, b.data() + 12, 4);
  return im::fuzz::run([&] {
    if (kind == uint32_t(im::PackKind::kTongueDb)) {
      (void)im::load_tongue_db_pack(path);
    } else {
      (void)im::peek_pack_extra(path);
      (void)im::load_mouth_db_manifest(path);
      (void)im::load_mouth_db_pack(path);
    }
  });
}
