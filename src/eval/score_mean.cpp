#include "eval/score_mean.h"

namespace cefm {

void ScoreMean::add_common(const Scores& s) {
  if (s.cd) {
    cd_ += *s.cd;
    ++cd_count_;
  }
  ri_ += s.ri;
  gce_ += s.gce;
  lce_ += s.lce;
  gce_f_ += s.gce_faces;
  lce_f_ += s.lce_faces;
  ++count_;
}

void ScoreMean::add_hamming(double hd, double rm, double rf) {
  hd_ += hd;
  rm_ += rm;
  rf_ += rf;
  ++hd_count_;
}

void ScoreMean::add(const Scores& s) {
  add_common(s);
  add_hamming(s.hd, s.rm, s.rf);
}

void ScoreMean::add_pair(const Scores& s) {
  add_common(s);
  add_hamming(s.hd, s.rm, s.rf);
  add_hamming(s.hd, s.rf, s.rm);
}

PsbScores ScoreMean::mean() const {
  PsbScores s;
  s.count = count_;
  s.cd_count = cd_count_;
  if (cd_count_ > 0) s.cd = cd_ / cd_count_;
  if (hd_count_ > 0) {
    s.hd = hd_ / hd_count_;
    s.rm = rm_ / hd_count_;
    s.rf = rf_ / hd_count_;
  }
  if (count_ > 0) {
    s.ri = ri_ / count_;
    s.gce = gce_ / count_;
    s.lce = lce_ / count_;
    s.gce_faces = gce_f_ / count_;
    s.lce_faces = lce_f_ / count_;
  }
  return s;
}

nlohmann::json scores_json(const Scores& s) {
  nlohmann::json j;
  j["cd"] = s.cd ? nlohmann::json(*s.cd) : nlohmann::json(nullptr);
  j["hd"] = s.hd;
  j["rm"] = s.rm;
  j["rf"] = s.rf;
  j["ri"] = s.ri;
  j["gce"] = s.gce;
  j["lce"] = s.lce;
  j["gce_faces"] = s.gce_faces;
  j["lce_faces"] = s.lce_faces;
  return j;
}

nlohmann::json scores_json(const PsbScores& s) {
  nlohmann::json j = scores_json(static_cast<const Scores&>(s));
  j["count"] = s.count;
  j["cd_count"] = s.cd_count;
  return j;
}

}  // namespace cefm
