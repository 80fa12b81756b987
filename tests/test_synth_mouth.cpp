// Tests of the synthetic mouth database (src/synth/mouth_images.h): the plan,
// determinism, and coarse checks that the pictures show what their labels
// say (an open /a/ has a dark cavity and white teeth, a closing frame does
// not; subjects look different).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "synth/mouth_images.h"

using namespace im::synth;

namespace {

constexpr int kW = kMouthImageWidth, kH = kMouthImageHeight;
constexpr size_t kBytes = size_t(kW) * kH * 4;

float luma(const uint8_t* p) { return 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]; }

std::vector<uint8_t> render(uint64_t seed, int n, int subjects, int index) {
  std::vector<uint8_t> px(kBytes);
  render_mouth_image(seed, n, subjects, index, px.data());
  return px;
}

// Pixels in the central box (where the mouth is) that look like the cavity
// (very dark) and like teeth (bright, nearly neutral: green close to red,
// which skin and lips are not).
struct Census {
  int dark = 0, teeth = 0;
};
Census census(const std::vector<uint8_t>& px) {
  Census c;
  for (int y = 50; y < 150; ++y)
    for (int x = 60; x < 180; ++x) {
      const uint8_t* p = px.data() + (size_t(y) * kW + x) * 4;
      const float l = luma(p);
      if (l < 28.0f) ++c.dark;
      if (l > 130.0f && p[1] > 0.88f * p[0]) ++c.teeth;
    }
  return c;
}

// Indices of the images of one (subject, label) in file order.
std::vector<int> utterance(const std::vector<MouthImageInfo>& plan, const std::string& subject,
                           const std::string& label) {
  std::vector<int> idx;
  for (int i = 0; i < int(plan.size()); ++i)
    if (plan[size_t(i)].subject == subject && plan[size_t(i)].label == label) idx.push_back(i);
  return idx;
}

}  // namespace

TEST(SynthMouth, LabelsAreTheElevenOfThePaper) {
  const std::vector<std::string> want = {"a", "i", "u", "e", "o", "te", "re", "je", "\xce\xb8" "e", "fa", "va"};
  EXPECT_EQ(mouth_labels(), want);
}

TEST(SynthMouth, PlanIsBalancedOverSubjectsAndLabels) {
  const std::vector<std::string> labels = mouth_labels();
  const std::set<std::string> label_set(labels.begin(), labels.end());
  for (const auto& [n, K] : std::vector<std::pair<int, int>>{
           {2213, 7}, {10, 7}, {77, 7}, {78, 7}, {1, 1}, {50, 4}, {200, 22}, {500, 64}, {33, 3}, {1000, 11}}) {
    SCOPED_TRACE("n=" + std::to_string(n) + " K=" + std::to_string(K));
    const auto plan = plan_mouth_db(1, n, K);
    ASSERT_EQ(int(plan.size()), n);
    std::map<std::string, int> per_subject, per_label;
    std::map<std::pair<std::string, std::string>, int> per_pair;
    for (int s = 1; s <= K; ++s) per_subject["s" + std::to_string(s)] = 0;
    for (const auto& l : labels) per_label[l] = 0;
    for (const auto& e : plan) {
      ASSERT_TRUE(per_subject.count(e.subject)) << e.subject;
      ASSERT_TRUE(label_set.count(e.label)) << e.label;
      // Frames of an utterance are consecutive, from 0.
      EXPECT_EQ(e.frame_in_utterance, (per_pair[std::make_pair(e.subject, e.label)]++));
      ++per_subject[e.subject];
      ++per_label[e.label];
    }
    auto spread = [](const std::map<std::string, int>& m) {
      int lo = 1 << 30, hi = 0;
      for (const auto& [k, v] : m) lo = std::min(lo, v), hi = std::max(hi, v);
      return hi - lo;
    };
    EXPECT_LE(spread(per_subject), 1);
    EXPECT_LE(spread(per_label), 1);
    int lo = 1 << 30, hi = 0;
    for (const auto& [k, v] : per_pair) lo = std::min(lo, v), hi = std::max(hi, v);
    if (n >= K * 11) EXPECT_LE(hi - lo, 1);
    else EXPECT_EQ(hi, 1);
  }
  // The paper's database: 7 subjects x 11 labels, 28 or 29 frames each.
  const auto plan = plan_mouth_db(1, 2213, 7);
  EXPECT_EQ(plan.front().subject, "s1");
  EXPECT_EQ(plan.back().subject, "s7");
  EXPECT_EQ(plan_mouth_db(1, 2213, 7).size(), plan_mouth_db(99, 2213, 7).size());
}

TEST(SynthMouth, DeterministicAndThreadIndependent) {
  const im::MouthDb a = make_mouth_db(3, 40, 2, 1);
  const im::MouthDb b = make_mouth_db(3, 40, 2, 2);
  const im::MouthDb c = make_mouth_db(3, 40, 2, 1);
  const im::MouthDb d = make_mouth_db(4, 40, 2, 2);
  ASSERT_EQ(a.rgba.size(), 40 * kBytes);
  EXPECT_TRUE(a.rgba == b.rgba) << "threads=1 and threads=2 differ";
  EXPECT_TRUE(a.rgba == c.rgba) << "two runs with the same seed differ";
  EXPECT_FALSE(a.rgba == d.rgba) << "a different seed gave the same images";
  // One image rendered alone is the same as in the database.
  const std::vector<uint8_t> one = render(3, 40, 2, 37);
  EXPECT_TRUE(std::equal(one.begin(), one.end(), a.image(37)));
  // Different frames of one utterance differ.
  EXPECT_FALSE(std::equal(a.image(0), a.image(0) + kBytes, a.image(1)));
}

TEST(SynthMouth, DatabaseLayout) {
  int calls = 0, last_done = -1, last_total = -1;
  const im::MouthDb db = make_mouth_db(5, 25, 3, 2, [&](int done, int total) {
    ++calls;
    EXPECT_GE(done, last_done);
    last_done = done;
    last_total = total;
  });
  EXPECT_EQ(db.width, 241);
  EXPECT_EQ(db.height, 201);
  ASSERT_EQ(db.count(), 25);
  EXPECT_EQ(db.rgba.size(), 25 * kBytes);
  EXPECT_GE(calls, 1);
  EXPECT_EQ(last_done, 25);
  EXPECT_EQ(last_total, 25);
  const auto plan = plan_mouth_db(5, 25, 3);
  for (int i = 0; i < db.count(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    EXPECT_EQ(db.entries[size_t(i)].file, name);
    EXPECT_EQ(db.entries[size_t(i)].subject, plan[size_t(i)].subject);
    EXPECT_EQ(db.entries[size_t(i)].label, plan[size_t(i)].label);
  }
  for (size_t i = 3; i < db.rgba.size(); i += 4) ASSERT_EQ(db.rgba[i], 255) << "alpha at byte " << i;
  // Progress on one thread too.
  int single_last = 0;
  make_mouth_db(5, 4, 1, 1, [&](int done, int) { single_last = done; });
  EXPECT_EQ(single_last, 4);
}

TEST(SynthMouth, ImagesAreNotFlat) {
  const im::MouthDb db = make_mouth_db(11, 66, 3, 0);
  for (int i = 0; i < db.count(); ++i) {
    double sum = 0, sum2 = 0;
    const uint8_t* p = db.image(i);
    for (int k = 0; k < kW * kH; ++k) {
      const double l = luma(p + size_t(k) * 4);
      sum += l;
      sum2 += l * l;
    }
    const double mean = sum / (kW * kH), sd = std::sqrt(std::max(0.0, sum2 / (kW * kH) - mean * mean));
    EXPECT_GT(sd, 8.0) << "image " << i << " (" << db.entries[size_t(i)].label << ") is nearly flat";
    // Smooth where photos are smooth: neighbouring skin pixels near the top
    // edge differ little (no hard-edged flat-colour patches or salt noise).
    double grad = 0;
    for (int y = 5; y < 25; ++y)
      for (int x = 5; x < 235; ++x) grad += std::fabs(luma(p + (size_t(y) * kW + x) * 4) - luma(p + (size_t(y) * kW + x + 1) * 4));
    EXPECT_LT(grad / (20.0 * 230.0), 4.0) << "image " << i;
  }
}

TEST(SynthMouth, OpenVowelShowsCavityAndTeeth) {
  // One subject, 10 frames per label: /a/ is images 0..9.
  for (uint64_t seed : {7ull, 8ull}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto plan = plan_mouth_db(seed, 110, 1);
    const std::vector<int> a = utterance(plan, "s1", "a");
    ASSERT_EQ(a.size(), 10u);
    const Census first = census(render(seed, 110, 1, a.front()));
    const Census peak = census(render(seed, 110, 1, a[a.size() / 2]));
    EXPECT_GT(peak.dark, 800) << "the open /a/ has no dark cavity";
    EXPECT_GT(peak.teeth, 80) << "the open /a/ shows no teeth";
    EXPECT_LT(first.dark * 4, peak.dark) << "the nearly closed first frame is as open as the peak";
    // Closed-ish labels open less than /a/ at their peaks.
    for (const char* closed : {"i", "fa", "va"}) {
      const std::vector<int> u = utterance(plan, "s1", closed);
      const Census c = census(render(seed, 110, 1, u[u.size() / 2]));
      EXPECT_LT(c.dark * 2, peak.dark) << closed;
    }
  }
}

TEST(SynthMouth, SubjectsDifferInSkin) {
  // 3 subjects x 11 labels, one image each; the corners are skin.
  const int K = 3, n = 33;
  const auto plan = plan_mouth_db(2, n, K);
  std::vector<std::array<double, 3>> mean(K, {0, 0, 0});
  std::vector<int> count(K, 0);
  for (int i = 0; i < n; ++i) {
    const int s = std::stoi(plan[size_t(i)].subject.substr(1)) - 1;
    const std::vector<uint8_t> px = render(2, n, K, i);
    for (int y = 2; y < 32; ++y)
      for (int x = 2; x < 32; ++x)
        for (int ch = 0; ch < 3; ++ch) mean[size_t(s)][size_t(ch)] += px[(size_t(y) * kW + x) * 4 + size_t(ch)];
    count[size_t(s)] += 30 * 30;
  }
  for (int s = 0; s < K; ++s)
    for (double& v : mean[size_t(s)]) v /= count[size_t(s)];
  for (int s = 0; s < K; ++s)
    for (int t = s + 1; t < K; ++t) {
      double d = 0;
      for (int ch = 0; ch < 3; ++ch) d += std::fabs(mean[size_t(s)][size_t(ch)] - mean[size_t(t)][size_t(ch)]);
      EXPECT_GT(d, 12.0) << "subjects s" << s + 1 << " and s" << t + 1 << " have the same skin";
    }
}

TEST(SynthMouth, BadArgumentsAreUsageErrors) {
  std::vector<uint8_t> px(kBytes);
  EXPECT_THROW(plan_mouth_db(1, 0, 7), im::UsageError);
  EXPECT_THROW(plan_mouth_db(1, -3, 7), im::UsageError);
  EXPECT_THROW(plan_mouth_db(1, 10, 0), im::UsageError);
  EXPECT_THROW(plan_mouth_db(1, 10, 65), im::UsageError);
  EXPECT_THROW(make_mouth_db(1, 0, 7), im::UsageError);
  EXPECT_THROW(make_mouth_db(1, 10, 65), im::UsageError);
  EXPECT_THROW(render_mouth_image(1, 10, 7, 10, px.data()), im::UsageError);
  EXPECT_THROW(render_mouth_image(1, 10, 7, -1, px.data()), im::UsageError);
  EXPECT_THROW(render_mouth_image(1, 10, 0, 0, px.data()), im::UsageError);
  EXPECT_NO_THROW(render_mouth_image(1, 10, 64, 9, px.data()));
  try {
    plan_mouth_db(1, 10, 65);
  } catch (const im::UsageError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("subjects"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}
