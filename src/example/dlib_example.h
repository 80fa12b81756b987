// The real example for the main job, built from material nobody on this
// project made: the photos in dlib's example directory
// /usr/share/doc/libdlib19.1/examples/faces/ (Debian package libdlib19.1) are
// real photographs from the PASCAL VOC 2011 data set, shipped by dlib with
// hand-checked 68-point face landmarks (iBUG 300-W scheme) in
// training_with_face_landmarks.xml and testing_with_face_landmarks.xml; the
// package marks them public domain (see docs/ecosystem.md, "Real material").
// The example is small: 43 labelled faces, most of them 30-60 pixels wide, so
// the mouth crops are strongly up-sampled and blurry. It is a stand-in for the
// paper's 2,213-image mouth database (7 subjects, 241x201), good for running
// the whole pipeline on real mouths, not for judging image quality.
//
// make_dlib_example() crops every labelled mouth to W x H (default 241x201):
// an axis-aligned rectangle centred on the bounding box of the lip landmarks
// 48-67, of aspect W:H, whose width is the outer-lip width (48-59) divided by
// kLipWidthFraction, so the lips fill the middle ~65 % of the width and the
// crop covers upper to lower lip plus skin. The rectangle is rounded to whole
// pixels, padded by border replication where it leaves the photo, and
// resampled with cv::resize INTER_CUBIC. One face is the query (the mouth
// of Tom_Cruise_avp_2014_4.jpg when it is labelled, else the face with the
// largest inner-lip opening: area of the polygon 60-67 over the squared
// outer-lip width); every other face goes into the database twice, as is
// (label "original") and mirrored left-right (label "mirrored"), with
// subject "<photo file> box <index in that photo's <image> element>".
//
// Output in out_dir:
//   mouth-db/      manifest.json + 000000.png ... (write_mouth_db)
//   query.png      the query's mouth crop, W x H RGB
//   mask.png       W x H 8-bit grey: 255 inside the query's inner-lip polygon
//                  (landmarks 60-67 mapped into the crop, cv::fillPoly), else 0
//   example.json   what was used: photos, XML files, box indices, crop
//                  rectangles (in photo pixels), the query and its opening.
// The output is deterministic: two runs give the same bytes.
#pragma once
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace im {

struct ExampleOptions {
  std::filesystem::path faces_dir = "/usr/share/doc/libdlib19.1/examples/faces";
  int width = 241, height = 201;
};

struct ExampleSummary {
  int db_images = 0;        // entries written to out_dir/mouth-db (originals + mirrors)
  int faces_used = 0;       // labelled faces with all lip landmarks (query included)
  int faces_skipped = 0;    // boxes without the lip landmarks 48-67
  std::string query_photo;  // photo file name of the query face, e.g. "2008_002506.jpg"
  int query_box = -1;       // box index of the query inside its photo's <image> element
  int mask_pixels = 0;      // pixels set to 255 in mask.png
};

// Builds the example in out_dir (created if needed). Throws InputError naming
// the file for a missing faces directory (and the package libdlib19.1 that
// provides it), a missing or malformed XML file, or an unreadable photo.
ExampleSummary make_dlib_example(const std::filesystem::path& out_dir, const ExampleOptions& opt = {});

// --- The pieces, exposed for tests ------------------------------------------

// One labelled face of a dlib image-metadata XML file.
struct LabelledFace {
  std::string photo;  // the <image file=...> attribute, relative to the XML's directory
  int box_index = 0;  // index of the <box> inside its <image> element
  int box_left = 0, box_top = 0, box_width = 0, box_height = 0;
  std::array<double, 68 * 2> parts{};  // x, y of part NN
  std::array<bool, 68> has_part{};
  bool has_lips() const {
    for (int i = 48; i < 68; ++i)
      if (!has_part[i]) return false;
    return true;
  }
};

// Parses <image file=...><box top= left= width= height=><part name='NN' x= y=/>
// ... of dlib's XML format (single or double quotes, comments, self-closing
// boxes). Boxes without parts are returned with has_part all false. Throws
// InputError "FILE: line N: ..." for a missing file or malformed markup.
std::vector<LabelledFace> parse_dlib_landmarks_xml(const std::filesystem::path& xml);

// Fraction of the crop width taken by the outer lips.
constexpr double kLipWidthFraction = 0.65;

}  // namespace im
