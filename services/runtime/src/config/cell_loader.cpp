#include "cdpr/runtime/config/cell_loader.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "cdpr/model/pose.hpp"
#include "cdpr/proto/cell.pb.h"
#include "field_checker.hpp"
#include "text_format_reader.hpp"

namespace cdpr::runtime {
namespace {

namespace pb = cdpr::config;
using detail::FieldChecker;
using detail::format_derived;
using detail::format_derived_vector;
using detail::format_number;
using detail::format_vector;
using detail::Range;

constexpr double kDegree = std::numbers::pi / 180.0;    // [rad/deg]
constexpr double kRpm = 2.0 * std::numbers::pi / 60.0;  // [rad/s per rpm]
constexpr double kMaxRate = 2000.0;                     // [Hz] fastest drive cycle supported
constexpr int kMaxOutput = 63;                          // highest digital output index (M62 P63)
constexpr double kCoincidence = 1e-3;                   // [m] points closer are the same point
constexpr double kPerpendicularity = 1e-3;              // |cos| accepted as perpendicular
constexpr std::uint32_t kFormatVersion = 1;

std::string cable_label(const std::vector<std::string>& names, int i) {
  const std::string& name = names[static_cast<std::size_t>(i)];
  return "cable " + (name.empty() ? std::to_string(i + 1) : name) + " (cables[" +
         std::to_string(i) + "])";
}

// Which text of the file a per-cable value came from, for messages.
std::string source_path(bool overridden, int cable, std::string_view leaf) {
  return overridden ? "cables[" + std::to_string(cable) + "].pulley." + std::string(leaf)
                    : "pulley_type." + std::string(leaf);
}

Mat3 box_inertia(double mass, const Vec3& size) {
  const Vec3 s2 = size.cwiseProduct(size);
  return (mass / 12.0 * Vec3(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y())).asDiagonal();
}

// Builds a CellModel from a parsed CellFile. Phase 1 reads and checks every field on its own and
// collects problems; phase 2 (only when phase 1 found none) checks the fields against each other.
class CellBuilder {
 public:
  CellBuilder(const pb::CellFile& file, std::string origin)
      : file_(file), check_(std::move(origin)) {}

  CellModel build() {
    read_header();
    read_cables();
    read_platform();
    read_limits();
    read_control();
    read_estimation_and_sensors();
    read_home();
    read_peripherals();
    read_stops();
    read_simulation_and_hmi();
    read_work_offsets();
    check_.throw_if_failed();
    check_consistency();
    check_.throw_if_failed();
    return cell_;
  }

 private:
  // Number of problems so far, to tell whether a group of fields read cleanly.
  [[nodiscard]] std::size_t mark() const { return check_.problems().size(); }
  [[nodiscard]] bool clean_since(std::size_t before) const { return mark() == before; }

  Pose read_pose(std::string_view leaf, bool present, const pb::PoseXyzRpy& pose) {
    if (!check_.require(leaf, present)) return {};
    const auto scope = check_.enter(leaf);
    Vec6 xyz_rpy;
    xyz_rpy << check_.number("x_m", pose.has_x_m(), pose.x_m(), Range::any()),
        check_.number("y_m", pose.has_y_m(), pose.y_m(), Range::any()),
        check_.number("z_m", pose.has_z_m(), pose.z_m(), Range::any()),
        check_.number("roll_deg", pose.has_roll_deg(), pose.roll_deg(), Range::closed(-360, 360)),
        check_.number("pitch_deg", pose.has_pitch_deg(), pose.pitch_deg(), Range::closed(-90, 90)),
        check_.number("yaw_deg", pose.has_yaw_deg(), pose.yaw_deg(), Range::closed(-360, 360));
    xyz_rpy.tail<3>() *= kDegree;
    return pose_from_xyz_rpy(xyz_rpy);
  }

  // ---------------------------------------------------------------------------------------------
  void read_header() {
    if (!file_.has_format_version()) {
      check_.missing("format_version", "expected 1");
    } else if (file_.format_version() != kFormatVersion) {
      check_.expected("format_version", std::to_string(file_.format_version()),
                      "1 (the cell-file version this software reads)");
    }
    cell_.name = check_.identifier("name", file_.has_name(), file_.name(), "_-");
    cell_.kinematic_model = check_.enumeration(
        "kinematic_model", file_.kinematic_model(), pb::KinematicModel_descriptor(),
        {{pb::KINEMATIC_MODEL_POINTS, KinematicModel::kPoints},
         {pb::KINEMATIC_MODEL_PULLEYS, KinematicModel::kPulleys}},
        KinematicModel::kPoints);
  }

  // ---------------------------------------------------------------------------------------------
  void read_cables() {
    // Shared cable type.
    CableParameters cable_type;
    if (check_.require("cable_type", file_.has_cable_type())) {
      const auto& m = file_.cable_type();
      const auto scope = check_.enter("cable_type");
      cable_type.young_modulus = check_.number("young_modulus_pa", m.has_young_modulus_pa(),
                                               m.young_modulus_pa(), Range::positive());
      cable_type.cross_section = check_.number("cross_section_m2", m.has_cross_section_m2(),
                                               m.cross_section_m2(), Range::positive());
      cable_type.dead_length = check_.number("dead_length_m", m.has_dead_length_m(),
                                             m.dead_length_m(), Range::non_negative());
    }

    // Shared pulley type.
    PulleyParameters pulley_type;
    std::optional<Vec3> type_reference;
    if (check_.require("pulley_type", file_.has_pulley_type())) {
      const auto& m = file_.pulley_type();
      const auto scope = check_.enter("pulley_type");
      pulley_type.radius =
          check_.number("radius_m", m.has_radius_m(), m.radius_m(), Range::non_negative());
      pulley_type.swivel_axis =
          check_.direction("swivel_axis", m.has_swivel_axis(), m.swivel_axis());
      type_reference =
          check_.optional_direction("reference_axis", m.has_reference_axis(), m.reference_axis());
      (void)check_.optional_number("sheave_diameter_m", m.has_sheave_diameter_m(),
                                   m.sheave_diameter_m(), Range::non_negative());
    }

    // Shared drive type.
    DriveParameters drive_type;
    std::optional<double> type_coulomb;
    std::optional<double> type_viscous;
    if (check_.require("drive_type", file_.has_drive_type())) {
      const auto& m = file_.drive_type();
      const auto scope = check_.enter("drive_type");
      drive_type.winch_radius = check_.number("winch_radius_m", m.has_winch_radius_m(),
                                              m.winch_radius_m(), Range::positive());
      drive_type.gear_ratio =
          check_.number("gear_ratio", m.has_gear_ratio(), m.gear_ratio(), Range::positive());
      drive_type.torque_limit = check_.number("torque_limit_nm", m.has_torque_limit_nm(),
                                              m.torque_limit_nm(), Range::positive());
      drive_type.nominal_torque = check_.number("nominal_torque_nm", m.has_nominal_torque_nm(),
                                                m.nominal_torque_nm(), Range::positive());
      drive_type.nominal_speed =
          kRpm * check_.number("nominal_speed_rpm", m.has_nominal_speed_rpm(),
                               m.nominal_speed_rpm(), Range::positive());
      drive_type.inertia = check_.number("inertia_kg_m2", m.has_inertia_kg_m2(), m.inertia_kg_m2(),
                                         Range::positive());
      type_coulomb = check_.optional_number("coulomb_friction_nm", m.has_coulomb_friction_nm(),
                                            m.coulomb_friction_nm(), Range::non_negative());
      type_viscous = check_.optional_number(
          "viscous_friction_nm_s_per_rad", m.has_viscous_friction_nm_s_per_rad(),
          m.viscous_friction_nm_s_per_rad(), Range::non_negative());
    }
    drive_type_ = drive_type;

    // The cables.
    const int count = file_.cables_size();
    if (count != kCableCount) {
      check_.fail("cables", ": " + std::to_string(count) + " entries given, " +
                                std::to_string(kCableCount) + " required");
    }
    cable_names_.assign(kCableCount, std::string());
    std::set<std::string> names;
    for (int i = 0; i < count; ++i) {
      const auto& m = file_.cables(i);
      const auto scope = check_.enter("cables", i);
      const bool stored = i < kCableCount;
      const auto index = static_cast<std::size_t>(std::min(i, kCableCount - 1));

      const std::string name = check_.text("name", m.has_name(), m.name());
      if (!name.empty() && !names.insert(name).second) {
        check_.fail("name", " = \"" + name + "\" is used by another cable, expected unique names");
      }
      const Vec3 exit_point = check_.vector("exit_point_m", m.has_exit_point_m(), m.exit_point_m());
      const Vec3 anchor =
          check_.vector("anchor_platform_m", m.has_anchor_platform_m(), m.anchor_platform_m());

      DriveParameters drive = drive_type;
      const auto coulomb =
          check_.optional_number("coulomb_friction_nm", m.has_coulomb_friction_nm(),
                                 m.coulomb_friction_nm(), Range::non_negative());
      const auto viscous = check_.optional_number(
          "viscous_friction_nm_s_per_rad", m.has_viscous_friction_nm_s_per_rad(),
          m.viscous_friction_nm_s_per_rad(), Range::non_negative());
      if (coulomb || type_coulomb) {
        drive.coulomb_friction = coulomb ? *coulomb : *type_coulomb;
      } else {
        check_.missing("coulomb_friction_nm", "and drive_type.coulomb_friction_nm is not given");
      }
      if (viscous || type_viscous) {
        drive.viscous_friction = viscous ? *viscous : *type_viscous;
      } else {
        check_.missing("viscous_friction_nm_s_per_rad",
                       "and drive_type.viscous_friction_nm_s_per_rad is not given");
      }

      CableParameters cable = cable_type;
      if (const auto dead = check_.optional_number("dead_length_m", m.has_dead_length_m(),
                                                   m.dead_length_m(), Range::non_negative())) {
        cable.dead_length = *dead;
      }

      PulleyParameters pulley = pulley_type;
      std::optional<Vec3> reference = type_reference;
      bool reference_overridden = false;
      bool swivel_overridden = false;
      bool radius_overridden = false;
      if (m.has_pulley()) {
        const auto& p = m.pulley();
        const auto pulley_scope = check_.enter("pulley");
        if (const auto radius = check_.optional_number("radius_m", p.has_radius_m(), p.radius_m(),
                                                       Range::non_negative())) {
          pulley.radius = *radius;
          radius_overridden = true;
        }
        if (const auto swivel =
                check_.optional_direction("swivel_axis", p.has_swivel_axis(), p.swivel_axis())) {
          pulley.swivel_axis = *swivel;
          swivel_overridden = true;
        }
        if (const auto axis = check_.optional_direction("reference_axis", p.has_reference_axis(),
                                                        p.reference_axis())) {
          reference = *axis;
          reference_overridden = true;
        }
        (void)check_.optional_number("sheave_diameter_m", p.has_sheave_diameter_m(),
                                     p.sheave_diameter_m(), Range::non_negative());
      }
      const Vec3& z = pulley.swivel_axis;
      if (reference) {
        const double cosine = reference->dot(z);
        if (std::abs(cosine) > kPerpendicularity) {
          problems_at_root(source_path(reference_overridden, i, "reference_axis") + " = " +
                           format_vector(*reference) + " is not perpendicular to the swivel axis " +
                           format_vector(z) + " of cable " +
                           (name.empty() ? std::to_string(i + 1) : name) + " (angle " +
                           format_derived(std::acos(std::clamp(cosine, -1.0, 1.0)) / kDegree) +
                           " deg), expected perpendicular");
        } else {
          pulley.reference_axis = (*reference - cosine * z).normalized();
        }
      } else {
        // Default: x of F_b made perpendicular to z_i, or y when z_i is along x.
        Vec3 axis = Vec3::UnitX() - Vec3::UnitX().dot(z) * z;
        if (axis.norm() < 0.1) axis = Vec3::UnitY() - Vec3::UnitY().dot(z) * z;
        pulley.reference_axis = axis.normalized();
      }

      if (stored) {
        cable_names_[index] = name;
        cell_.exit_points.col(i) = exit_point;
        cell_.anchors_platform.col(i) = anchor;
        cell_.cables[index] = cable;
        cell_.drives[index] = drive;
        cell_.pulleys[index] = pulley;
        radius_source_[index] = source_path(radius_overridden, i, "radius_m");
        swivel_source_[index] = source_path(swivel_overridden, i, "swivel_axis");
      }
    }
  }

  // A problem whose text already starts with a field path from the root.
  void problems_at_root(const std::string& text) { check_.fail_file(text); }

  // ---------------------------------------------------------------------------------------------
  void read_platform() {
    if (check_.require("platform", file_.has_platform())) {
      const auto& m = file_.platform();
      const auto scope = check_.enter("platform");
      auto& p = cell_.platform;
      p.mass = check_.number("mass_kg", m.has_mass_kg(), m.mass_kg(), Range::positive());
      p.center_of_mass =
          check_.vector("center_of_mass_m", m.has_center_of_mass_m(), m.center_of_mass_m());
      switch (m.inertia_source_case()) {
        case pb::Platform::kInertiaKgM2: {
          const auto& t = m.inertia_kg_m2();
          const auto inertia_scope = check_.enter("inertia_kg_m2");
          const std::size_t before = mark();
          const double ixx = check_.number("ixx", t.has_ixx(), t.ixx(), Range::positive());
          const double iyy = check_.number("iyy", t.has_iyy(), t.iyy(), Range::positive());
          const double izz = check_.number("izz", t.has_izz(), t.izz(), Range::positive());
          const double ixy = check_.number("ixy", t.has_ixy(), t.ixy(), Range::any());
          const double ixz = check_.number("ixz", t.has_ixz(), t.ixz(), Range::any());
          const double iyz = check_.number("iyz", t.has_iyz(), t.iyz(), Range::any());
          p.inertia_at_com << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
          if (clean_since(before)) {
            const Vec3 principal =
                Eigen::SelfAdjointEigenSolver<Mat3>(p.inertia_at_com).eigenvalues();
            const double tolerance = 1e-9 * principal.cwiseAbs().maxCoeff();
            if (principal.minCoeff() <= 0.0 ||
                principal(0) + principal(1) < principal(2) - tolerance) {
              check_.fail("", " has principal moments " + format_derived_vector(principal) +
                                  " kg·m^2, expected a physical inertia (all > 0, each at most "
                                  "the sum of the other two)");
            }
          }
          break;
        }
        case pb::Platform::kInertiaBoxM: {
          const Vec3 box =
              check_.vector("inertia_box_m", true, m.inertia_box_m(), Range::positive());
          p.inertia_at_com = box_inertia(p.mass, box);
          break;
        }
        case pb::Platform::INERTIA_SOURCE_NOT_SET:
          check_.missing("inertia_kg_m2", "or platform.inertia_box_m");
          break;
      }
      cell_.platform_size = check_.vector("size_m", m.has_size_m(), m.size_m(), Range::positive());
    }

    std::set<std::string> names;
    for (int i = 0; i < file_.loads_size(); ++i) {
      const auto& m = file_.loads(i);
      const auto scope = check_.enter("loads", i);
      const std::string name = check_.text("name", m.has_name(), m.name());
      if (!name.empty() && !names.insert(name).second) {
        check_.fail("name", " = \"" + name + "\" is used by another load, expected unique names");
      }
      const double mass = check_.number("total_mass_kg", m.has_total_mass_kg(), m.total_mass_kg(),
                                        Range::positive());
      cell_.named_loads.emplace_back(name, mass);
    }
    cell_.payload_limit = check_.number("payload_limit_kg", file_.has_payload_limit_kg(),
                                        file_.payload_limit_kg(), Range::positive());
  }

  // ---------------------------------------------------------------------------------------------
  MotionLimits read_motion(const pb::MotionLimits& m) {
    MotionLimits limits;
    limits.linear_speed = check_.number("linear_speed_m_s", m.has_linear_speed_m_s(),
                                        m.linear_speed_m_s(), Range::positive());
    limits.linear_acceleration =
        check_.number("linear_acceleration_m_s2", m.has_linear_acceleration_m_s2(),
                      m.linear_acceleration_m_s2(), Range::positive());
    limits.linear_jerk = check_.number("linear_jerk_m_s3", m.has_linear_jerk_m_s3(),
                                       m.linear_jerk_m_s3(), Range::positive());
    limits.angular_speed =
        kDegree * check_.number("angular_speed_deg_s", m.has_angular_speed_deg_s(),
                                m.angular_speed_deg_s(), Range::positive());
    limits.angular_acceleration =
        kDegree * check_.number("angular_acceleration_deg_s2", m.has_angular_acceleration_deg_s2(),
                                m.angular_acceleration_deg_s2(), Range::positive());
    limits.angular_jerk =
        kDegree * check_.number("angular_jerk_deg_s3", m.has_angular_jerk_deg_s3(),
                                m.angular_jerk_deg_s3(), Range::positive());
    return limits;
  }

  void read_limits() {
    if (check_.require("tension", file_.has_tension())) {
      const auto& m = file_.tension();
      const auto scope = check_.enter("tension");
      const std::size_t before = mark();
      auto& t = cell_.tension;
      t.min = check_.number("min_n", m.has_min_n(), m.min_n(), Range::non_negative());
      t.max = check_.number("max_n", m.has_max_n(), m.max_n(), Range::positive());
      t.slack_alarm = check_.number("slack_alarm_n", m.has_slack_alarm_n(), m.slack_alarm_n(),
                                    Range::non_negative());
      t.trip = check_.number("trip_n", m.has_trip_n(), m.trip_n(), Range::positive());
      t.stop_reserve = check_.optional_number("stop_reserve_n", m.has_stop_reserve_n(), m.stop_reserve_n(),
                                              Range::non_negative())
                           .value_or(0.0);
      if (clean_since(before)) {
        if (t.slack_alarm > t.min) {
          check_.fail("slack_alarm_n", " = " + format_number(t.slack_alarm) +
                                           " is above tension.min_n = " + format_number(t.min) +
                                           ", expected slack_alarm_n <= min_n");
        }
        if (!(t.min < t.max)) {
          check_.fail("min_n", " = " + format_number(t.min) + " is not below tension.max_n = " +
                                   format_number(t.max) + ", expected min_n < max_n");
        }
        if (!(t.max < t.trip)) {
          check_.fail("max_n", " = " + format_number(t.max) + " is not below tension.trip_n = " +
                                   format_number(t.trip) + ", expected max_n < trip_n");
        }
        if (t.min < t.max && !(2.0 * t.stop_reserve < t.max - t.min)) {
          check_.fail("stop_reserve_n", " = " + format_number(t.stop_reserve) +
                                            " leaves no tension range: expected stop_reserve_n < (max_n - min_n) / 2 = " +
                                            format_number(0.5 * (t.max - t.min)));
        }
      }
    }

    if (check_.require("motion", file_.has_motion())) {
      const auto scope = check_.enter("motion");
      cell_.motion = read_motion(file_.motion());
    }
    if (file_.has_cleaning_motion()) {
      const auto scope = check_.enter("cleaning_motion");
      cell_.cleaning_motion = read_motion(file_.cleaning_motion());
      has_cleaning_motion_ = true;
    }

    if (check_.require("workspace", file_.has_workspace())) {
      const auto& m = file_.workspace();
      const auto scope = check_.enter("workspace");
      const std::size_t before = mark();
      cell_.workspace.min = check_.vector("min_m", m.has_min_m(), m.min_m());
      cell_.workspace.max = check_.vector("max_m", m.has_max_m(), m.max_m());
      if (clean_since(before)) {
        static constexpr std::array<const char*, 3> kAxes = {"x", "y", "z"};
        for (int k = 0; k < 3; ++k) {
          if (!(cell_.workspace.min(k) < cell_.workspace.max(k))) {
            check_.fail(std::string("min_m.") + kAxes[static_cast<std::size_t>(k)],
                        " = " + format_number(cell_.workspace.min(k)) +
                            " is not below workspace.max_m." + kAxes[static_cast<std::size_t>(k)] +
                            " = " + format_number(cell_.workspace.max(k)) + ", expected min < max");
          }
        }
      }
    }
  }

  // ---------------------------------------------------------------------------------------------
  void read_control() {
    if (!check_.require("control", file_.has_control())) return;
    const auto& m = file_.control();
    const auto scope = check_.enter("control");
    auto& c = cell_.control;
    const std::size_t before_rate = mark();
    c.rate =
        check_.number("rate_hz", m.has_rate_hz(), m.rate_hz(), Range::open_closed(0, kMaxRate));
    rate_valid_ = clean_since(before_rate) && c.rate > 0.0;
    c.architecture =
        check_.enumeration("architecture", m.architecture(), pb::Architecture_descriptor(),
                           {{pb::ARCHITECTURE_PC1, Architecture::kPC1},
                            {pb::ARCHITECTURE_PC2, Architecture::kPC2},
                            {pb::ARCHITECTURE_PC2_PLUS, Architecture::kPC2Plus},
                            {pb::ARCHITECTURE_PC3, Architecture::kPC3},
                            {pb::ARCHITECTURE_PCE, Architecture::kPCE},
                            {pb::ARCHITECTURE_TC1, Architecture::kTC1},
                            {pb::ARCHITECTURE_TC2, Architecture::kTC2}},
                           Architecture::kPC1);
    c.controller = check_.enumeration(
        "controller", m.controller(), pb::Controller_descriptor(),
        {{pb::CONTROLLER_PD, ControllerKind::kPD}, {pb::CONTROLLER_SML, ControllerKind::kSML}},
        ControllerKind::kPD);

    // PD gains: the file is per degree (seed table 4.1), the model per radian.
    if (m.has_pd()) {
      const auto& g = m.pd();
      const auto pd_scope = check_.enter("pd");
      c.pd.kp = check_.number("kp_nm_per_deg", g.has_kp_nm_per_deg(), g.kp_nm_per_deg(),
                              Range::positive()) /
                kDegree;
      c.pd.kd = check_.number("kd_nm_s_per_deg", g.has_kd_nm_s_per_deg(), g.kd_nm_s_per_deg(),
                              Range::non_negative()) /
                kDegree;
    } else if (m.controller() == pb::CONTROLLER_PD) {
      check_.missing("pd", "control.controller is CONTROLLER_PD");
    }

    // SML gains stay in the seed's degree units (see SmlGains).
    if (m.has_sml()) {
      const auto& g = m.sml();
      const auto sml_scope = check_.enter("sml");
      auto& s = c.sml;
      s.lambda =
          check_.number("lambda_per_s", g.has_lambda_per_s(), g.lambda_per_s(), Range::positive());
      s.beta = check_.number("beta", g.has_beta(), g.beta(), Range::positive());
      s.eps_sigma = check_.number("eps_sigma_deg_s", g.has_eps_sigma_deg_s(), g.eps_sigma_deg_s(),
                                  Range::positive());
      s.eps_sigma_dot = check_.number("eps_sigma_dot_deg_s2", g.has_eps_sigma_dot_deg_s2(),
                                      g.eps_sigma_dot_deg_s2(), Range::positive());
      const std::size_t before = mark();
      s.k1 = check_.number("k1", g.has_k1(), g.k1(), Range::positive());
      s.k2 = check_.number("k2", g.has_k2(), g.k2(), Range::positive());
      if (clean_since(before) && !(s.k1 > s.k2)) {
        check_.fail("k1", " = " + format_number(s.k1) + " is not above control.sml.k2 = " +
                              format_number(s.k2) + ", expected K1 > K2 > 0");
      }
      s.sigma_dot_filter_hz =
          check_.number("sigma_dot_filter_hz", g.has_sigma_dot_filter_hz(), g.sigma_dot_filter_hz(),
                        rate_valid_ ? Range::open_open(0, c.rate / 2.0) : Range::positive());
    } else if (m.controller() == pb::CONTROLLER_SML) {
      check_.missing("sml", "control.controller is CONTROLLER_SML");
    }

    if (check_.require("tda", m.has_tda())) {
      const auto& t = m.tda();
      const auto tda_scope = check_.enter("tda");
      auto& d = c.tda;
      d.method =
          check_.enumeration("method", t.method(), pb::TdaMethod_descriptor(),
                             {{pb::TDA_METHOD_PSEUDO_INVERSE, TdaMethod::kPseudoInverse},
                              {pb::TDA_METHOD_CLOSED_FORM, TdaMethod::kClosedForm},
                              {pb::TDA_METHOD_CLOSED_FORM_IMPROVED, TdaMethod::kClosedFormImproved},
                              {pb::TDA_METHOD_BARYCENTER, TdaMethod::kBarycenter},
                              {pb::TDA_METHOD_STIFFNESS_ORIENTED, TdaMethod::kStiffnessOriented}},
                             TdaMethod::kBarycenter);
      const bool sotda = t.method() == pb::TDA_METHOD_STIFFNESS_ORIENTED;
      const std::string because = "control.tda.method is TDA_METHOD_STIFFNESS_ORIENTED";
      if (sotda || t.selection() != pb::SOTDA_SELECTION_UNSPECIFIED) {
        d.selection =
            check_.enumeration("selection", t.selection(), pb::SotdaSelection_descriptor(),
                               {{pb::SOTDA_SELECTION_CORNERS, SotdaSelection::kCorners},
                                {pb::SOTDA_SELECTION_GRID, SotdaSelection::kGrid}},
                               SotdaSelection::kCorners);
      }
      if (t.selection() == pb::SOTDA_SELECTION_GRID || t.has_grid_resolution()) {
        d.grid_resolution = static_cast<int>(check_.integer(
            "grid_resolution", t.has_grid_resolution(), t.grid_resolution(), 2, 10000));
      }
      if (sotda && !t.has_nu()) {
        check_.missing("nu", because);
      } else if (const auto nu = check_.optional_number("nu", t.has_nu(), t.nu(),
                                                        Range::closed_open(0.0, 1.0))) {
        d.nu = *nu;
      }
      if (sotda && !t.has_disturbance_direction()) {
        check_.missing("disturbance_direction", because);
      } else if (const auto dir = check_.optional_direction("disturbance_direction",
                                                            t.has_disturbance_direction(),
                                                            t.disturbance_direction())) {
        d.disturbance_direction = *dir;
      }
      if (sotda && !t.has_probe_wrench()) {
        check_.missing("probe_wrench", because);
      } else if (t.has_probe_wrench()) {
        const std::size_t before = mark();
        d.probe_wrench = check_.wrench("probe_wrench", true, t.probe_wrench());
        if (sotda && clean_since(before) && d.probe_wrench.norm() == 0.0) {
          check_.fail("probe_wrench",
                      " is zero, expected a small wrench along the disturbance "
                      "(e.g. the water-jet reaction)");
        }
      }
    }

    c.friction_sign_speed =
        check_.number("friction_sign_speed_rad_s", m.has_friction_sign_speed_rad_s(),
                      m.friction_sign_speed_rad_s(), Range::positive());
    c.tension_loop_gain =
        check_.number("tension_loop_gain_rad_per_n", m.has_tension_loop_gain_rad_per_n(),
                      m.tension_loop_gain_rad_per_n(), Range::non_negative());
    c.tension_loop_limit = check_.number("tension_loop_limit_rad", m.has_tension_loop_limit_rad(),
                                         m.tension_loop_limit_rad(), Range::non_negative());
  }

  // ---------------------------------------------------------------------------------------------
  void read_estimation_and_sensors() {
    if (check_.require("estimation", file_.has_estimation())) {
      const auto& m = file_.estimation();
      const auto scope = check_.enter("estimation");
      auto& e = cell_.estimation;
      e.model = check_.enumeration("model", m.model(), pb::KinematicModel_descriptor(),
                                   {{pb::KINEMATIC_MODEL_POINTS, KinematicModel::kPoints},
                                    {pb::KINEMATIC_MODEL_PULLEYS, KinematicModel::kPulleys}},
                                   KinematicModel::kPoints);
      e.source =
          check_.enumeration("tension_source", m.tension_source(), pb::TensionSource_descriptor(),
                             {{pb::TENSION_SOURCE_FORCE_SENSORS, TensionSource::kForceSensors},
                              {pb::TENSION_SOURCE_MOTOR_TORQUES, TensionSource::kMotorTorques}},
                             TensionSource::kMotorTorques);
      e.filter_cutoff = check_.number(
          "filter_cutoff_hz", m.has_filter_cutoff_hz(), m.filter_cutoff_hz(),
          rate_valid_ ? Range::open_open(0, cell_.control.rate / 2.0) : Range::positive());
      e.max_speed = check_.number("max_speed_m_s", m.has_max_speed_m_s(), m.max_speed_m_s(),
                                  Range::positive());
      e.max_acceleration = check_.number("max_acceleration_m_s2", m.has_max_acceleration_m_s2(),
                                         m.max_acceleration_m_s2(), Range::positive());
      e.min_tension = check_.number("min_tension_n", m.has_min_tension_n(), m.min_tension_n(),
                                    Range::non_negative());
    }

    if (check_.require("force_sensors", file_.has_force_sensors())) {
      const auto& m = file_.force_sensors();
      const auto scope = check_.enter("force_sensors");
      auto& s = cell_.force_sensors;
      s.present = check_.flag("present", m.has_present(), m.present());
      if (s.present) {
        const std::size_t before = mark();
        s.range = check_.number("range_n", m.has_range_n(), m.range_n(), Range::positive());
        s.noise_sigma = check_.number("noise_sigma_n", m.has_noise_sigma_n(), m.noise_sigma_n(),
                                      Range::non_negative());
        if (clean_since(before)) {
          (void)check_.optional_number("calibrated_range_n", m.has_calibrated_range_n(),
                                       m.calibrated_range_n(), Range::open_closed(0, s.range));
        }
      }
    }
  }

  // ---------------------------------------------------------------------------------------------
  void read_home() {
    if (!check_.require("home", file_.has_home())) return;
    const auto& m = file_.home();
    const auto scope = check_.enter("home");
    cell_.home = read_pose("pose", m.has_pose(), m.pose());
    cell_.calibration_tensions = check_.cable_vector("calibration_tensions_n",
                                                     m.calibration_tensions_n(), Range::positive());
    cell_.home_motor_angles =
        check_.cable_vector("home_motor_angles_rad", m.home_motor_angles_rad(), Range::any());
  }

  // ---------------------------------------------------------------------------------------------
  void read_peripherals() {
    for (int i = 0; i < file_.magnets_size(); ++i) {
      const auto& m = file_.magnets(i);
      const auto scope = check_.enter("magnets", i);
      Magnet magnet;
      magnet.position_platform = check_.vector("position_platform_m", m.has_position_platform_m(),
                                               m.position_platform_m());
      magnet.radius = check_.number("radius_m", m.has_radius_m(), m.radius_m(), Range::positive());
      magnet.capacity =
          check_.number("capacity_kg", m.has_capacity_kg(), m.capacity_kg(), Range::positive());
      cell_.magnets.push_back(magnet);
    }

    // Water jet and tool axis first: the outputs depend on them.
    if (check_.require("water_jet", file_.has_water_jet())) {
      const auto& m = file_.water_jet();
      const auto scope = check_.enter("water_jet");
      auto& jet = cell_.water_jet;
      jet.present = check_.flag("present", m.has_present(), m.present());
      if (jet.present) {
        jet.pressure =
            check_.number("pressure_pa", m.has_pressure_pa(), m.pressure_pa(), Range::positive());
        jet.reaction = check_.wrench("reaction", m.has_reaction(), m.reaction());
        jet.ramp = check_.optional_number("ramp_s", m.has_ramp_s(), m.ramp_s(), Range::closed(0.0, 10.0)).value_or(0.0);
      }
    }
    if (check_.require("tool_axis", file_.has_tool_axis())) {
      const auto& m = file_.tool_axis();
      const auto scope = check_.enter("tool_axis");
      auto& axis = cell_.tool_axis;
      axis.present = check_.flag("present", m.has_present(), m.present());
      if (axis.present) {
        axis.direction_platform = check_.direction("direction_platform", m.has_direction_platform(),
                                                   m.direction_platform());
        axis.stroke = check_.number("stroke_m", m.has_stroke_m(), m.stroke_m(), Range::positive());
        axis.speed_limit = check_.number("speed_limit_m_s", m.has_speed_limit_m_s(),
                                         m.speed_limit_m_s(), Range::positive());
        if (m.has_motor_count()) {
          (void)check_.integer("motor_count", true, m.motor_count(), 1, 16);
        }
      }
    }

    const bool needs_outputs = file_.magnets_size() > 0 || cell_.water_jet.present;
    if (file_.has_outputs() || needs_outputs) {
      if (!file_.has_outputs()) {
        check_.missing("outputs", "the cell has magnets or a water jet");
      } else {
        const auto& m = file_.outputs();
        const auto scope = check_.enter("outputs");
        if (m.magnet_size() != file_.magnets_size()) {
          check_.fail("magnet", ": " + std::to_string(m.magnet_size()) + " entries given, " +
                                    std::to_string(file_.magnets_size()) +
                                    " required (one per entry of magnets)");
        }
        std::vector<std::pair<int, std::string>> used;  // output -> field
        const auto use = [&](int output, const std::string& leaf) {
          for (const auto& [other, other_leaf] : used) {
            if (other == output) {
              check_.fail(leaf, " = " + std::to_string(output) + " is already used by " +
                                    check_.path(other_leaf) + ", expected distinct outputs");
              return;
            }
          }
          used.emplace_back(output, leaf);
        };
        for (int i = 0; i < m.magnet_size(); ++i) {
          const std::string leaf = "magnet[" + std::to_string(i) + "]";
          const std::size_t before = mark();
          const auto output =
              static_cast<int>(check_.integer(leaf, true, m.magnet(i), 0, kMaxOutput));
          if (clean_since(before)) {
            use(output, leaf);
            cell_.magnet_outputs.push_back(output);
          }
        }
        if (cell_.water_jet.present) {
          const std::size_t before = mark();
          const auto output = static_cast<int>(
              check_.integer("water_jet", m.has_water_jet(), m.water_jet(), 0, kMaxOutput));
          if (clean_since(before)) {
            use(output, "water_jet");
            cell_.water_jet.output = output;
          }
        } else if (m.has_water_jet()) {
          check_.fail("water_jet", " = " + std::to_string(m.water_jet()) +
                                       " is set, but water_jet.present is false");
        }
      }
    }

    std::set<std::string> ids;
    for (int i = 0; i < file_.plates_size(); ++i) {
      const auto& m = file_.plates(i);
      const auto scope = check_.enter("plates", i);
      Plate plate;
      plate.id = check_.text("id", m.has_id(), m.id());
      if (!plate.id.empty() && !ids.insert(plate.id).second) {
        check_.fail("id", " = \"" + plate.id + "\" is used by another plate, expected unique ids");
      }
      plate.category = check_.text("category", m.has_category(), m.category());
      plate.mass = check_.number("mass_kg", m.has_mass_kg(), m.mass_kg(), Range::positive());
      const std::size_t before = mark();
      plate.size = check_.vector("size_m", m.has_size_m(), m.size_m(), Range::positive());
      plate.position =
          check_.vector("rest_position_m", m.has_rest_position_m(), m.rest_position_m());
      plate.center_of_mass_offset = check_.vector(
          "center_of_mass_offset_m", m.has_center_of_mass_offset_m(), m.center_of_mass_offset_m());
      if (clean_since(before) &&
          (plate.center_of_mass_offset.cwiseAbs().array() > 0.5 * plate.size.array() + 1e-9)
              .any()) {
        check_.fail("center_of_mass_offset_m", " = " + format_vector(plate.center_of_mass_offset) +
                                                   " lies outside the plate (half size " +
                                                   format_derived_vector(0.5 * plate.size) +
                                                   " m), expected inside");
      }
      cell_.plates.push_back(plate);
    }
  }

  // ---------------------------------------------------------------------------------------------
  StopCategory read_category(std::string_view leaf, int raw) {
    return check_.enumeration(
        leaf, raw, pb::StopCategory_descriptor(),
        {{pb::STOP_CATEGORY_STO, StopCategory::kSto}, {pb::STOP_CATEGORY_SS1, StopCategory::kSs1}},
        StopCategory::kSto);
  }

  void read_stops() {
    if (!check_.require("stops", file_.has_stops())) return;
    const auto& m = file_.stops();
    const auto scope = check_.enter("stops");
    auto& s = cell_.stop;
    s.profile = check_.enumeration("profile", m.profile(), pb::StopProfile_descriptor(),
                                   {{pb::STOP_PROFILE_FIXED_WINDOW, StopProfileKind::kFixedWindow},
                                    {pb::STOP_PROFILE_TIME_OPTIMAL, StopProfileKind::kTimeOptimal}},
                                   StopProfileKind::kFixedWindow);
    s.window = check_.number("window_s", m.has_window_s(), m.window_s(), Range::positive());
    s.jerk_limit = check_.number("jerk_limit_m_s3", m.has_jerk_limit_m_s3(), m.jerk_limit_m_s3(),
                                 Range::positive());
    s.deceleration_limit = check_.number("deceleration_limit_m_s2", m.has_deceleration_limit_m_s2(),
                                         m.deceleration_limit_m_s2(), Range::positive());
    s.brake_delay = check_.number("brake_delay_s", m.has_brake_delay_s(), m.brake_delay_s(),
                                  Range::closed(0.0, 1.0));
    s.operator_stop = read_category("operator_stop", m.operator_stop());
    s.default_category = read_category("default_category", m.default_category());
    std::set<std::string> causes;
    for (int i = 0; i < m.rules_size(); ++i) {
      const auto& r = m.rules(i);
      const auto rule_scope = check_.enter("rules", i);
      const std::string cause = check_.identifier("cause", r.has_cause(), r.cause(), "_.");
      if (!cause.empty() && !causes.insert(cause).second) {
        check_.fail("cause", " = \"" + cause + "\" has another rule, expected one rule per cause");
      }
      s.categories.emplace_back(cause, read_category("category", r.category()));
    }
    s.safely_limited_speed =
        check_.number("safely_limited_speed_m_s", m.has_safely_limited_speed_m_s(),
                      m.safely_limited_speed_m_s(), Range::positive());
    s.torque_until_braked = check_.flag("torque_until_braked", m.has_torque_until_braked(), m.torque_until_braked());
  }

  // ---------------------------------------------------------------------------------------------
  // ---------------------------------------------------------------------------------------------
  void read_work_offsets() {
    static constexpr std::array<std::string_view, 9> kSystems = {
        "G54", "G55", "G56", "G57", "G58", "G59", "G59.1", "G59.2", "G59.3"};
    std::set<int> systems;
    std::set<std::string> pieces;
    for (int i = 0; i < file_.work_offsets_size(); ++i) {
      const auto& m = file_.work_offsets(i);
      const auto scope = check_.enter("work_offsets", i);
      WorkOffset w;
      const std::string system = check_.text("system", m.has_system(), m.system());
      w.system = 0;
      for (std::size_t k = 0; k < kSystems.size(); ++k) {
        if (system == kSystems[k]) w.system = static_cast<int>(k) + 1;
      }
      if (!system.empty() && w.system == 0) {
        check_.expected("system", "\"" + system + "\"",
                        "one of G54 G55 G56 G57 G58 G59 G59.1 G59.2 G59.3");
      } else if (w.system != 0 && !systems.insert(w.system).second) {
        check_.fail("system", " = \"" + system + "\" is used by another work offset, expected unique systems");
      }
      w.work_piece = check_.text("work_piece", m.has_work_piece(), m.work_piece());
      if (!w.work_piece.empty() && !pieces.insert(w.work_piece).second) {
        check_.fail("work_piece", " = \"" + w.work_piece + "\" is used by another work offset, expected unique work pieces");
      }
      w.origin = check_.vector("origin_m", m.has_origin_m(), m.origin_m());
      w.rotation = check_.number("rotation_deg", m.has_rotation_deg(), m.rotation_deg(),
                                 Range::closed(-360, 360)) * kDegree;
      cell_.work_offsets.push_back(w);
    }
  }

  void read_simulation_and_hmi() {
    if (check_.require("simulation", file_.has_simulation())) {
      const auto& m = file_.simulation();
      const auto scope = check_.enter("simulation");
      auto& s = cell_.simulation;
      s.substeps =
          static_cast<int>(check_.integer("substeps", m.has_substeps(), m.substeps(), 1, 1000));
      const double damping =
          check_.number("cable_damping_n_s_per_m", m.has_cable_damping_n_s_per_m(),
                        m.cable_damping_n_s_per_m(), Range::non_negative());
      for (auto& cable : cell_.cables) cable.damping = damping;
      s.torque_noise_sigma = check_.number("torque_noise_sigma_nm", m.has_torque_noise_sigma_nm(),
                                           m.torque_noise_sigma_nm(), Range::non_negative());
      if (!m.has_encoder_counts_per_rev()) {
        check_.missing("encoder_counts_per_rev", "0 for an ideal encoder");
      } else {
        const std::uint32_t counts = m.encoder_counts_per_rev();
        s.encoder_resolution = counts == 0 ? 0.0 : 2.0 * std::numbers::pi / counts;
      }
      if (!m.has_seed()) {
        check_.missing("seed");
      } else {
        s.seed = m.seed();
      }
      s.contact_tolerance = check_.number("contact_tolerance_m", m.has_contact_tolerance_m(),
                                          m.contact_tolerance_m(), Range::positive());
    }

    if (check_.require("hmi", file_.has_hmi())) {
      const auto& m = file_.hmi();
      const auto scope = check_.enter("hmi");
      cell_.hmi.allow_anonymous_viewers = check_.flag(
          "allow_anonymous_viewers", m.has_allow_anonymous_viewers(), m.allow_anonymous_viewers());
      if (check_.require("camera", m.has_camera())) {
        const auto& c = m.camera();
        const auto camera_scope = check_.enter("camera");
        const Pose pose = read_pose("pose_platform", c.has_pose_platform(), c.pose_platform());
        cell_.hmi.camera.position_platform = pose.position;
        cell_.hmi.camera.rotation_platform = pose.rotation;
        cell_.hmi.camera.vertical_fov =
            kDegree * check_.number("vertical_fov_deg", c.has_vertical_fov_deg(),
                                    c.vertical_fov_deg(), Range::open_open(0.0, 180.0));
        cell_.hmi.camera.stream_url = c.stream_url();
      }
    }
  }

  // ---------------------------------------------------------------------------------------------
  // Phase 2: fields against each other (every field is present and valid here).
  void check_consistency() {
    // Work offset origins inside the workspace box (a program's zero is a place P can reach).
    const auto& box = cell_.workspace;
    for (std::size_t i = 0; i < cell_.work_offsets.size(); ++i) {
      const Vec3& o = cell_.work_offsets[i].origin;
      if ((o.array() < box.min.array()).any() || (o.array() > box.max.array()).any()) {
        check_.fail("work_offsets[" + std::to_string(i) + "].origin_m",
                    " = " + format_vector(o) + " (" + cell_.work_offsets[i].work_piece +
                        ") is outside the workspace box " + format_vector(box.min) + " .. " +
                        format_vector(box.max) + " m, expected inside");
      }
    }
    check_geometry();
    check_limits();
    check_architecture();
    check_peripherals();
  }

  void check_geometry() {
    // Distinct exit points and anchors.
    for (int i = 0; i < kCableCount; ++i) {
      for (int j = 0; j < i; ++j) {
        if ((cell_.exit_points.col(i) - cell_.exit_points.col(j)).norm() < kCoincidence) {
          check_.fail("cables[" + std::to_string(i) + "].exit_point_m",
                      " = " + format_vector(cell_.exit_points.col(i)) +
                          " coincides with the exit "
                          "point of " +
                          cable_label(cable_names_, j) + ", expected distinct exit points");
        }
        if ((cell_.anchors_platform.col(i) - cell_.anchors_platform.col(j)).norm() < kCoincidence) {
          check_.fail("cables[" + std::to_string(i) + "].anchor_platform_m",
                      " = " + format_vector(cell_.anchors_platform.col(i)) +
                          " coincides with the anchor of " + cable_label(cable_names_, j) +
                          ", expected distinct anchors");
        }
      }
    }

    // Geometry at the home pose: each cable must have a length, and a pulley must fit.
    const Pose& home = cell_.home;
    for (int i = 0; i < kCableCount; ++i) {
      const auto index = static_cast<std::size_t>(i);
      const Vec3 a = cell_.exit_points.col(i);
      const Vec3 b = home.position + home.rotation * cell_.anchors_platform.col(i);
      const Vec3 d = b - a;
      const double distance = d.norm();
      const PulleyParameters& pulley = cell_.pulleys[index];
      if (distance < kCoincidence) {
        check_.fail_file(cable_label(cable_names_, i) + ": the anchor " + format_derived_vector(b) +
                         " is at the exit point at the home pose, expected a cable length > 0");
        continue;
      }
      if (pulley.radius <= 0.0) continue;
      if (pulley.radius >= distance) {
        check_.fail_file(radius_source_[index] + " = " + format_number(pulley.radius) +
                         " is larger than the distance " + format_derived(distance) +
                         " m from the exit point to the anchor of " + cable_label(cable_names_, i) +
                         " at the home pose");
        continue;
      }
      const Vec3& z = pulley.swivel_axis;
      const Vec3 h = d - d.dot(z) * z;
      if (h.norm() < kCoincidence) {
        check_.fail_file(swivel_source_[index] + " = " + format_vector(z) + ": the anchor of " +
                         cable_label(cable_names_, i) +
                         " lies on the swivel axis at the home pose (pulley singularity), expected "
                         "an anchor off the axis");
        continue;
      }
      const Vec3 centre = a + pulley.radius * h.normalized();
      const double from_centre = (b - centre).norm();
      if (from_centre <= pulley.radius) {
        check_.fail_file(radius_source_[index] + " = " + format_number(pulley.radius) +
                         " puts the anchor of " + cable_label(cable_names_, i) +
                         " inside the sheave at the home pose (" + format_derived(from_centre) +
                         " m from the sheave centre), expected a smaller radius");
      }
    }

    // Home pose inside the workspace box.
    const Vec3& p = home.position;
    const auto& box = cell_.workspace;
    if ((p.array() < box.min.array()).any() || (p.array() > box.max.array()).any()) {
      check_.fail("home.pose", ": position " + format_vector(p) +
                                   " m is outside the workspace box " + format_vector(box.min) +
                                   " .. " + format_vector(box.max) + " m, expected inside");
    }

    // Workspace box inside the frame: within the exit points' x-y extent, below the highest one.
    const Vec3 frame_min = cell_.exit_points.rowwise().minCoeff();
    const Vec3 frame_max = cell_.exit_points.rowwise().maxCoeff();
    static constexpr std::array<const char*, 2> kAxes = {"x", "y"};
    for (int k = 0; k < 2; ++k) {
      const std::string axis = kAxes[static_cast<std::size_t>(k)];
      const std::string span = ", the exit points span " + axis + " in [" +
                               format_number(frame_min(k)) + ", " + format_number(frame_max(k)) +
                               "] m, expected the workspace inside the frame";
      if (box.min(k) < frame_min(k)) {
        check_.fail("workspace.min_m." + axis,
                    " = " + format_number(box.min(k)) + " is outside the frame" + span);
      }
      if (box.max(k) > frame_max(k)) {
        check_.fail("workspace.max_m." + axis,
                    " = " + format_number(box.max(k)) + " is outside the frame" + span);
      }
    }
    if (box.max.z() > frame_max.z()) {
      check_.fail("workspace.max_m.z", " = " + format_number(box.max.z()) +
                                           " is above the highest exit point z = " +
                                           format_number(frame_max.z()) + " m, expected below");
    }
  }

  void check_limits() {
    const auto& t = cell_.tension;
    const double per_newton = drive_type_.length_per_radian();  // [N·m per N] = r_w / N
    if (t.max * per_newton > drive_type_.torque_limit) {
      check_.fail(
          "tension.max_n",
          " = " + format_number(t.max) + " needs " + format_derived(t.max * per_newton) +
              " N·m per motor (r_w / N = " + format_derived(per_newton) +
              " m), above drive_type.torque_limit_nm = " + format_number(drive_type_.torque_limit));
    }
    if (cell_.force_sensors.present && cell_.force_sensors.range < t.trip) {
      check_.fail("force_sensors.range_n",
                  " = " + format_number(cell_.force_sensors.range) + " is below tension.trip_n = " +
                      format_number(t.trip) + ", expected the sensors to measure the trip tension");
    }
    for (int i = 0; i < kCableCount; ++i) {
      if (cell_.calibration_tensions(i) > t.trip) {
        check_.fail("home.calibration_tensions_n[" + std::to_string(i) + "]",
                    " = " + format_number(cell_.calibration_tensions(i)) +
                        " is above tension.trip_n = " + format_number(t.trip));
      }
    }

    // Masses against the payload limit.
    if (cell_.platform.mass > cell_.payload_limit) {
      check_.fail("platform.mass_kg",
                  " = " + format_number(cell_.platform.mass) +
                      " is above payload_limit_kg = " + format_number(cell_.payload_limit));
    }
    for (std::size_t i = 0; i < cell_.named_loads.size(); ++i) {
      const auto& [name, mass] = cell_.named_loads[i];
      if (mass > cell_.payload_limit) {
        check_.fail("loads[" + std::to_string(i) + "].total_mass_kg",
                    " = " + format_number(mass) + " (" + name +
                        ") is above payload_limit_kg = " + format_number(cell_.payload_limit));
      }
    }
    for (std::size_t i = 0; i < cell_.plates.size(); ++i) {
      const double total = cell_.platform.mass + cell_.plates[i].mass;
      if (total > cell_.payload_limit) {
        check_.fail("plates[" + std::to_string(i) + "].mass_kg",
                    " = " + format_number(cell_.plates[i].mass) + ": with the platform " +
                        format_derived(total) +
                        " kg, above payload_limit_kg = " + format_number(cell_.payload_limit));
      }
    }

    // Process limits within the machine limits.
    if (has_cleaning_motion_) {
      const auto& machine = cell_.motion;
      const auto& process = cell_.cleaning_motion;
      const std::array<std::tuple<const char*, double, double, double>, 6> pairs = {{
          {"linear_speed_m_s", process.linear_speed, machine.linear_speed, 1.0},
          {"linear_acceleration_m_s2", process.linear_acceleration, machine.linear_acceleration,
           1.0},
          {"linear_jerk_m_s3", process.linear_jerk, machine.linear_jerk, 1.0},
          {"angular_speed_deg_s", process.angular_speed, machine.angular_speed, kDegree},
          {"angular_acceleration_deg_s2", process.angular_acceleration,
           machine.angular_acceleration, kDegree},
          {"angular_jerk_deg_s3", process.angular_jerk, machine.angular_jerk, kDegree},
      }};
      for (const auto& [leaf, value, limit, unit] : pairs) {
        if (value > limit * (1.0 + 1e-12)) {
          check_.fail(std::string("cleaning_motion.") + leaf,
                      " = " + format_derived(value / unit) + " is above motion." + leaf + " = " +
                          format_derived(limit / unit) + ", expected within the machine limits");
        }
      }
    }

    if (cell_.stop.safely_limited_speed < cell_.motion.linear_speed) {
      check_.fail(
          "stops.safely_limited_speed_m_s",
          " = " + format_number(cell_.stop.safely_limited_speed) +
              " is below motion.linear_speed_m_s = " + format_number(cell_.motion.linear_speed) +
              ", expected >= (normal motion would stop the cell)");
    }
  }

  void check_architecture() {
    const auto& c = cell_.control;
    const bool sensors = cell_.force_sensors.present;
    if (cell_.estimation.source == TensionSource::kForceSensors && !sensors) {
      check_.fail("estimation.tension_source",
                  " = TENSION_SOURCE_FORCE_SENSORS, but force_sensors.present is false, expected "
                  "TENSION_SOURCE_MOTOR_TORQUES");
    }
    if (c.architecture == Architecture::kPCE && !sensors) {
      check_.fail(
          "control.architecture",
          " = ARCHITECTURE_PCE needs measured tensions, but force_sensors.present is false");
    }
    if ((c.architecture == Architecture::kTC1 || c.architecture == Architecture::kTC2) &&
        c.tda.method == TdaMethod::kPseudoInverse) {
      check_.fail("control.tda.method",
                  " = TDA_METHOD_PSEUDO_INVERSE ignores the tension bounds, expected a bounded "
                  "method with a tension-controlled architecture (TC1, TC2)");
    }
  }

  void check_peripherals() {
    const Vec3 half = 0.5 * cell_.platform_size;
    for (std::size_t i = 0; i < cell_.magnets.size(); ++i) {
      const Vec3& position = cell_.magnets[i].position_platform;
      if ((position.cwiseAbs().array() > half.array() + 1e-9).any()) {
        check_.fail("magnets[" + std::to_string(i) + "].position_platform_m",
                    " = " + format_vector(position) + " is outside the platform box (half size " +
                        format_derived_vector(half) + " m), expected on the platform");
      }
    }
  }

  const pb::CellFile& file_;
  FieldChecker check_;
  CellModel cell_;
  DriveParameters drive_type_;
  std::vector<std::string> cable_names_;
  std::array<std::string, kCableCount> radius_source_;
  std::array<std::string, kCableCount> swivel_source_;
  bool rate_valid_ = false;
  bool has_cleaning_motion_ = false;
};

}  // namespace

CellModel parse_cell_text(std::string_view text, std::string_view origin) {
  pb::CellFile file;
  detail::parse_text_format(text, origin, file);
  return CellBuilder(file, std::string(origin)).build();
}

CellModel load_cell(const std::filesystem::path& path) {
  return parse_cell_text(detail::read_text_file(path), path.string());
}

}  // namespace cdpr::runtime
