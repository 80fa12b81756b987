// The tongue schedule meets the tongue database (paper 5.2.2): how many
// images each combination's set has (what the planner stretches in time) and
// which database image an animation frame shows.
#pragma once
#include "phonetics/planner.h"
#include "tonguedb/tongue_db.h"

namespace im {

// The set sizes of a database, for phon::plan_tongue: parts[k] = {in, peak,
// out} of combination k's set; {0, 0, 0} when the database has no such set.
phon::SetShapes shapes_from_db(const TongueDb& db);

// Which tongue image a frame shows: the plan's frame -> its combination's
// set in the database -> the image index in db.rgba (-1: no tongue), and
// whether the tip curls (peak frames of a combination with A(re) or B(ra)).
// Precisely: curl on a "peak" frame inside the visible frames of one of the
// combination's A(re) / B(ra) units (so in "C(pe)-A(re)-B(ta)" the C and B
// peak frames do not curl). Frames outside the plan: image -1. Throws
// InputError when the database lacks the plan's set or the plan's image index
// lies past the set's images (a plan made for another database).
struct TongueFrame {
  int image = -1;
  bool curl = false;
};
TongueFrame tongue_frame(const phon::Plan& plan, const TongueDb& db, int frame);

}  // namespace im
