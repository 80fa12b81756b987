#include "tonguedb/schedule.h"

#include "core/error.h"

namespace im {

phon::SetShapes shapes_from_db(const TongueDb& db) {
  phon::SetShapes s;
  for (const auto& set : db.sets)
    if (set.combination >= 0 && set.combination < phon::kCombinationCount)
      s.parts[size_t(set.combination)] = {int(set.in.size()), int(set.peak.size()), int(set.out.size())};
  return s;
}

TongueFrame tongue_frame(const phon::Plan& plan, const TongueDb& db, int frame) {
  TongueFrame tf;
  if (frame < 0 || frame >= int(plan.frames.size())) return tf;
  const phon::PlanFrame& pf = plan.frames[size_t(frame)];
  if (pf.combination < 0 || pf.image < 0) return tf;
  const phon::PlanCombination& c = plan.combinations.at(size_t(pf.combination));
  const TongueDb::Set* set = db.find(c.index);
  if (!set) throw InputError(where("tongue-db", c.name, "the plan needs this set; the database has none"));
  if (pf.image >= set->count())
    throw InputError(where("tongue-db", c.name, "the plan's image lies past the set's images"));
  tf.image = set->first_image + pf.image;
  // Curl: peak frames inside the visible frames of an A(re) or B(ra) unit of
  // this combination.
  if (pf.part == phon::FramePart::kPeak) {
    for (int u = c.first_unit; u <= c.last_unit && u < int(plan.units.size()); ++u) {
      const phon::PlanUnit& un = plan.units[size_t(u)];
      if ((un.pattern == phon::Pattern::kAre || un.pattern == phon::Pattern::kBra) && frame >= un.visible_first &&
          frame < un.visible_end)
        tf.curl = true;
    }
  }
  return tf;
}

}  // namespace im
