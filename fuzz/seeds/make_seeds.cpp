// Writes the seed corpora of the fuzz harnesses (fuzz/*.cpp) into DIR/<target>/,
// from the synthetic speaker: `innermouth-fuzz-seeds DIR`. Run by
// tools/fuzz.sh; nothing of it is committed. Small on purpose (the glTF is
// 3 frames long and its texture small) so the fuzzers run fast.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "mouthdb/mouth_db.h"
#include "pack/pack.h"
#include "synth/head_gltf.h"
#include "synth/rng.h"
#include "synth/sentence.h"
#include "synth/speaker.h"
#include "synth/teeth_photo.h"
#include "synth/tongue_images.h"
#include "tonguedb/tongue_db.h"

namespace fs = std::filesystem;

namespace {

fs::path root;

void put(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(root / target);
  std::ofstream(root / target / name, std::ios::binary) << bytes;
}
void put(const std::string& target, const std::string& name, const std::vector<uint8_t>& b) {
  put(target, name, std::string(b.begin(), b.end()));
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
std::vector<uint8_t> encode(const cv::Mat& m, const std::string& ext, std::vector<int> params = {}) {
  std::vector<uint8_t> out;
  cv::imencode(ext, m, out, params);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: innermouth-fuzz-seeds DIR\n");
    return 2;
  }
  root = argv[1];
  const uint64_t seed = 7;
  const auto sp = im::synth::make_speaker(seed);
  const auto sentence = im::synth::demo_sentence();

  // glTF: the speaker's head, 3 frames.
  const auto head = im::synth::make_head(seed, sp, sentence, 3, 30);
  put("gltf", "head.glb", head.glb);

  // Syllables: the demo sentence in the paper's format, and variants.
  std::string syl, syl_marks;
  for (const auto& s : sentence) syl += s.text + ": " + std::to_string(s.frame) + "\n";
  put("syllables", "sentence.txt", syl);
  put("syllables", "crlf.txt", "\xEF\xBB\xBF" "ai: 3\r\nte: 9\r\n# note\r\nk.a: 20\r\n");
  put("syllables", "short.txt", "ma: 1\n");

  // TextGrids: long and short text forms, a phone tier and a word tier.
  const std::string phones[][3] = {{"0", "0.2", ""}, {"0.2", "0.4", "AY1"}, {"0.4", "0.5", "T"},
                                   {"0.5", "0.66", "EY1"}, {"0.66", "0.76", "K"}, {"0.76", "0.8", "AH0"},
                                   {"0.8", "1.0", ""}};
  std::string lf = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0 \nxmax = 1 \ntiers? <exists> \n"
                   "size = 2 \nitem []: \n    item [1]:\n        class = \"IntervalTier\" \n        name = \"words\" \n"
                   "        xmin = 0 \n        xmax = 1 \n        intervals: size = 1 \n        intervals [1]:\n"
                   "            xmin = 0 \n            xmax = 1 \n            text = \"i take a\" \n"
                   "    item [2]:\n        class = \"IntervalTier\" \n        name = \"phones\" \n        xmin = 0 \n"
                   "        xmax = 1 \n        intervals: size = 7 \n";
  std::string sf = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n7\n";
  for (int i = 0; i < 7; ++i) {
    lf += "        intervals [" + std::to_string(i + 1) + "]:\n            xmin = " + phones[i][0] +
          " \n            xmax = " + phones[i][1] + " \n            text = \"" + phones[i][2] + "\" \n";
    sf += phones[i][0] + "\n" + phones[i][1] + "\n\"" + phones[i][2] + "\"\n";
  }
  put("textgrid", "long.TextGrid", lf);
  put("textgrid", "short.TextGrid", sf);

  // JSON (first byte picks the parser, fuzz_json.cpp): mouth manifest, tongue
  // manifest, teeth landmarks, animation landmarks.
  const fs::path tmp = root / ".tmp";
  fs::remove_all(tmp);
  im::MouthDb mdb;
  mdb.width = 16;
  mdb.height = 12;
  mdb.frame.centre_x = 8;
  mdb.frame.centre_y = 6;
  mdb.frame.half_width = 5;
  for (int i = 0; i < 3; ++i) mdb.entries.push_back({"m" + std::to_string(i) + ".png", "s1", i ? "" : "open"});
  mdb.rgba = im::synth::noise_bytes(mdb.image_bytes() * 3, seed);
  for (size_t i = 3; i < mdb.rgba.size(); i += 4) mdb.rgba[i] = 255;
  im::write_mouth_db(tmp / "mouth", mdb);
  const std::string mman = slurp(tmp / "mouth" / "manifest.json");
  put("json", "mouth-manifest.json", std::string(1, '\0') + mman);
  im::TongueDb tdb = im::synth::make_tongue_sets(seed, sp, {0, 5}, 1);
  im::write_tongue_db(tmp / "tongue", tdb);
  put("json", "tongue-manifest.json", std::string(1, '\1') + slurp(tmp / "tongue" / "manifest.json"));
  const auto photo = im::synth::make_teeth_photo(seed, sp, 640, 480);
  put("json", "teeth-landmarks.json", std::string(1, '\2') + im::synth::teeth_landmarks_json(photo, "photo.png"));
  std::string alm = "{\"format\": \"innermouth-landmarks\", \"version\": 1, \"mesh\": 0, \"points\": {}}";
  put("json", "animation-landmarks.json", std::string(1, '\3') + head.landmarks_json);
  put("json", "animation-landmarks-min.json", std::string(1, '\3') + alm);

  // Packs: a small mouth database (sealed seeds are of even size: fuzz_pack.cpp).
  im::write_pack(tmp / "mouth.pack", im::PackKind::kMouthDb, mman, mdb.width, mdb.height, mdb.count(),
                 mdb.rgba.data());
  std::string mp = slurp(tmp / "mouth.pack");
  put("pack", "mouth.pack", mp);
  im::write_pack(tmp / "tongue.pack", im::PackKind::kTongueDb, slurp(tmp / "tongue" / "manifest.json"), tdb.width,
                 tdb.height, int(tdb.rgba.size() / (size_t(tdb.width) * tdb.height * 4)), tdb.rgba.data());
  put("pack", "tongue.pack", slurp(tmp / "tongue.pack"));

  // Images: the teeth photo small, as PNG (RGB, grey, RGBA, 16-bit) and JPEG.
  cv::Mat rgba(photo.image.height, photo.image.width, CV_8UC4, const_cast<uint8_t*>(photo.image.px.data()));
  cv::Mat bgr, small, grey, g16;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  cv::resize(bgr, small, cv::Size(64, 48), 0, 0, cv::INTER_AREA);
  cv::cvtColor(small, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(g16, CV_16U, 257.0);
  put("image", "photo.png", encode(small, ".png"));
  put("image", "grey.png", encode(grey, ".png"));
  put("image", "grey16.png", encode(g16, ".png"));
  put("image", "photo.jpg", encode(small, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 80}));
  put("image", "progressive.jpg", encode(small, ".jpg", {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  fs::remove_all(tmp);
  std::printf("fuzz seeds in %s\n", root.c_str());
  return 0;
}
