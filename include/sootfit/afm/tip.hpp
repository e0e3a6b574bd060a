#pragma once
// The AFM tip: a rigid body (sphere or three-face pyramid, apex down) whose
// surface interacts with each particle at its closest point, counted once
// (physics.md section 6). The tip follows the protocol (filter mode) or hangs
// on the cantilever spring from a base that follows it (coupled mode).
#include <array>
#include <optional>
#include <vector>

#include "sootfit/afm/protocol.hpp"
#include "sootfit/dem/contact_law.hpp"
#include "sootfit/dem/hamaker.hpp"
#include "sootfit/dem/interaction.hpp"
#include "sootfit/dem/surface_contacts.hpp"

namespace sootfit::afm {

using dem::Vec3;

enum class TipShape { Sphere, Pyramid };

struct TipGeometry {
  TipShape shape = TipShape::Sphere;
  double radius_m = 0.0;            // sphere
  std::array<Vec3, 3> base_m{};     // pyramid: base vertices relative to the apex

  static TipGeometry sphere(double radius_m);
  // The published pyramid: base vertices (-6s,-3s,5s), (6s,-3s,5s), (0,6s,5s).
  static TipGeometry published_pyramid(double scale_m);
};

// Closest point of the tip surface to the point x, with the apex at `apex`:
// the unit normal from that surface point towards x and the distance.
struct SurfacePoint {
  Vec3 normal;
  double distance;
};
SurfacePoint closest_surface_point(const TipGeometry& tip, const Vec3& apex, const Vec3& x);
// Whether x lies inside the tip's body (the sphere, or the pyramid closed by its base).
bool inside_tip(const TipGeometry& tip, const Vec3& apex, const Vec3& x);
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// The cantilever spring of the coupled mode.
struct CoupledCantilever {
  double k_c_N_m;
  double mass_kg;
  double gamma_kg_s;
};

struct TipParams {
  TipGeometry geometry;
  std::optional<dem::ContactParams> contact;
  std::optional<dem::HamakerLaw> hamaker;  // geometry is set from the tip shape
};

class TipBody final : public dem::CopyableInteraction<TipBody> {
 public:
  TipBody(const TipParams& params, const Protocol& protocol, double x_m, double y_m,
          std::optional<CoupledCantilever> cantilever, std::size_t n_particles, double radius_m);

  void add_forces(dem::ParticleState& state, double hist_dt, const dem::ForceScope& scope) override;
  double potential_energy(const dem::ParticleState& state) const override;
  std::string name() const override { return "tip"; }
  void kick(double half_dt_s) override;
  void drift(double t_next_s, double dt_s) override;
  std::vector<std::size_t> touching(const dem::ParticleState& state) const override;
  std::optional<dem::FreeCoordinate> free_coordinate() override;

  // Holds the base (coupled mode) or the tip (rigid) at z_m from now on; on
  // the cantilever the tip stays where it is and the deflection takes up the move.
  void hold_base_at(double z_m);
  // Quasi-static shortcut: a tip on its cantilever that no particle acts on
  // at its last evaluation, and none would act on anywhere on the straight
  // way to its spring's rest position, is put there at rest (its one
  // equilibrium). True when it moved; the caller then re-evaluates forces.
  bool settle_if_free(const dem::ParticleState& state);
  // The particles the tip acts on now: touching it, or within its Hamaker cut-off.
  std::vector<std::size_t> acted_on(const dem::ParticleState& state) const;
  // On the cantilever: the tip at its spring's rest position, at rest
  // (quasi-static shortcuts; the caller re-evaluates forces).
  void put_at_rest();
  // On the cantilever: the tip moved by dz_m (its deflection with it), at rest.
  void shift_on_cantilever(double dz_m);
  // Holds the tip still on its cantilever (its velocity zero, its kicks
  // ignored) while `frozen`: a real cantilever is some 1e8 times heavier than
  // a particle and does not move within the nanoseconds of a snap.
  void freeze(bool frozen);

  // z-force of all particles on the tip at the last evaluation (positive:
  // pushed up, i.e. compression), summed in particle order.
  double force_z_N() const { return force_z_; }
  const Vec3& apex() const { return apex_; }
  double base_z_m() const { return base_z_; }
  double deflection_m() const { return deflection_; }
  bool coupled() const { return cantilever_.has_value(); }

 private:
  template <bool kContact, class M, bool kHamaker>
  void loop(dem::ParticleState& state, double hist_dt);
  double velocity_z() const;
  bool acts_on(const Vec3& x, const Vec3& apex) const;
  bool acts_on_any(const dem::ParticleState& state, const Vec3& apex) const;

  TipParams params_;
  std::optional<dem::HamakerForce> hamaker_;
  Protocol protocol_;
  std::optional<CoupledCantilever> cantilever_;
  double radius_;
  double time_ = 0.0;
  double base_z_;
  double deflection_ = 0.0;       // tip z minus base z (coupled mode)
  double deflection_rate_ = 0.0;
  bool frozen_ = false;
  Vec3 apex_;
  double force_z_ = 0.0;
  // A pyramid's lateral face planes (outward unit normals through the apex):
  // the largest signed distance of a particle centre to them is a lower bound
  // of its distance to the faces, so a particle beyond interaction range by
  // that bound is skipped without the closest point (an exact skip: its force
  // would be zero).
  std::array<Vec3, 3> face_normals_{};
  bool face_planes_ = false;
  double interaction_gap_m_ = 0.0;  // beyond this gap no force: the Hamaker cut-off, or 0 (contact only)
  double reach_;                  // beyond this centre distance from the apex nothing interacts
  dem::SurfaceContacts contacts_;
};

}  // namespace sootfit::afm
