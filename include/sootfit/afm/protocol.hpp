#pragma once
// The prescribed vertical path of the tip (filter mode) or of the cantilever
// base (coupled mode): z(t) and dz/dt (physics.md section 6).
namespace sootfit::afm {

// Approach at a constant speed to a turnaround height, optional dwell, then
// retraction at a constant speed to a final height.
struct LinearProfile {
  double approach_speed_m_s;
  double turnaround_z_m;
  double dwell_s = 0.0;
  double retract_speed_m_s;
  double final_z_m;
};

// The published smooth reversal: v(t) = v tanh(c (t - t_rev)), i.e.
// -v + 2 v (1/2 + 1/2 tanh(c (t - t_rev))), over a stated duration.
struct SmoothReversalProfile {
  double speed_m_s;
  double t_rev_s;
  double sharpness_1_s;
  double duration_s;
};

class Protocol {
 public:
  Protocol(double start_z_m, const LinearProfile& profile);
  Protocol(double start_z_m, const SmoothReversalProfile& profile);
  // The path held at one height (the quasi-static protocol moves it in steps
  // between relaxations): z = z_m, v = 0.
  static Protocol held_at(double z_m);

  double z(double t_s) const;
  double v(double t_s) const;
  double duration_s() const { return duration_; }
  double start_z_m() const { return z0_; }
  // Speed of the tip during the approach, as stated by the scene.
  double approach_speed_m_s() const;

 private:
  enum class Kind { Linear, SmoothReversal, Held };
  Protocol(Kind kind, double start_z_m);
  Kind kind_;
  double z0_;
  LinearProfile linear_{};
  SmoothReversalProfile smooth_profile_{};
  double t_turn_ = 0.0, t_dwell_end_ = 0.0;
  double duration_ = 0.0;
};

}  // namespace sootfit::afm
