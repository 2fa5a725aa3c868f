#pragma once
// JSON files of `cdpr calibrate` (the core library stays Eigen-only: all JSON lives here).
//
// Self-calibration data file (`calibrate simulate` writes it, `calibrate self` reads it); lengths
// in m, angles in degrees, cables 1..8 at indices 0..7, poses in measurement order:
//   {
//     "model": "m1" | "m2" | "m3",                 // model that generated the data (informational)
//     "poses": [ { "delta_lengths": [8],            // [m] dl_ij relative to the first pose
//                  "tensions": [8] }, ... ],        // [N] optional (required by m3, --use-tensions)
//     "initial": { "exit_points": [[x, y, z] x 8],  // [m] initial guess; the fixed coordinates
//                                                   //     keep these values
//                  "initial_lengths": [8],          // [m] L_i,0 (m2/m3: including the arc)
//                  "poses": [[x, y, z, roll, pitch, yaw], ...] },  // one per pose [m, deg]
//     "fixed": ["A2x", "A2y", ...],                 // optional; default A2x,A2y,A2z,A3y,A3z,A7z
//     "truth": { same keys as "initial" }           // optional (simulated data)
//   }
// Every field is checked; an error names the field ("poses[3].delta_lengths: 7 entries, expected 8").
//
// Friction sweep file (`calibrate friction --data`): JSON
//   { "motors": [ { "motor": 1, "samples": [[speed, torque], ...] }, ... ] }   speed [rad/s],
//   torque [N·m] (motor side), or CSV with the header "motor,speed,torque" and one sample a line.

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cdpr/calibration/calibration_data.hpp"
#include "cdpr/calibration/friction_identification.hpp"
#include "cli_support.hpp"

namespace cdpr::tools::calibration_json {

using nlohmann::json;
inline constexpr double kDeg = std::numbers::pi / 180.0;

// Concatenation that avoids GCC 12's -Wrestrict false positive on "literal" + std::string.
template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string s;
  (s.append(parts), ...);
  return s;
}

struct DataError : CommandFailure {
  explicit DataError(const std::string& message) : CommandFailure(message, 1) {}
};

inline const json& member(const json& object, const char* key, const std::string& path) {
  if (!object.is_object()) throw DataError(cat(path, ": expected an object"));
  const auto it = object.find(key);
  if (it == object.end()) throw DataError(cat(path.empty() ? "" : path + ".", key, ": missing"));
  return *it;
}

inline double number(const json& value, const std::string& path) {
  if (!value.is_number()) {
    throw DataError(cat(path, ": expected a number, got ", value.is_null() ? "null" : value.dump()));
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) throw DataError(cat(path, ": not a finite number"));
  return v;
}

inline const json& array(const json& value, std::size_t size, const std::string& path) {
  if (!value.is_array()) throw DataError(cat(path, ": expected an array"));
  if (size > 0 && value.size() != size) {
    throw DataError(cat(path, ": ", std::to_string(value.size()), " entries, expected ",
                        std::to_string(size)));
  }
  return value;
}

inline std::string index(const std::string& path, std::size_t i) {
  return cat(path, "[", std::to_string(i), "]");
}

inline CableVector cable_vector(const json& value, const std::string& path) {
  array(value, kCableCount, path);
  CableVector v;
  for (int i = 0; i < kCableCount; ++i) v(i) = number(value[static_cast<std::size_t>(i)], index(path, static_cast<std::size_t>(i)));
  return v;
}

inline CablePoints points(const json& value, const std::string& path) {
  array(value, kCableCount, path);
  CablePoints a;
  for (std::size_t i = 0; i < kCableCount; ++i) {
    const auto p = index(path, i);
    array(value[i], 3, p);
    for (std::size_t k = 0; k < 3; ++k) a(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = number(value[i][k], index(p, k));
  }
  return a;
}

inline Pose pose(const json& value, const std::string& path) {
  array(value, 6, path);
  Vec6 x;
  for (std::size_t k = 0; k < 6; ++k) x(static_cast<Eigen::Index>(k)) = number(value[k], index(path, k)) * (k >= 3 ? kDeg : 1.0);
  return pose_from_xyz_rpy(x);
}

inline calibration::CalibrationGeometry geometry(const json& value, const std::string& path) {
  calibration::CalibrationGeometry g;
  g.exit_points = points(member(value, "exit_points", path), cat(path, ".exit_points"));
  g.initial_lengths = cable_vector(member(value, "initial_lengths", path), cat(path, ".initial_lengths"));
  const json& poses = array(member(value, "poses", path), 0, cat(path, ".poses"));
  for (std::size_t j = 0; j < poses.size(); ++j) g.poses.push_back(pose(poses[j], index(cat(path, ".poses"), j)));
  return g;
}

inline json points_json(const CablePoints& a) {
  json out = json::array();
  for (int i = 0; i < kCableCount; ++i) out.push_back({a(0, i), a(1, i), a(2, i)});
  return out;
}

inline json geometry_json(const calibration::CalibrationGeometry& g) {
  json poses = json::array();
  for (const auto& p : g.poses) poses.push_back(pose_json(p));
  return {{"exit_points", points_json(g.exit_points)},
          {"initial_lengths", vector_json(g.initial_lengths)},
          {"poses", poses}};
}

inline json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandFailure(cat(path, ": cannot open"), 1);
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw DataError(cat(path, ": not valid JSON (NaN and Infinity are not JSON numbers): ", e.what()));
  }
}

// Reads a self-calibration data file; structural errors name the field.
inline calibration::SelfCalibrationData read_data(const json& root) {
  calibration::SelfCalibrationData data;
  if (root.contains("model")) {
    const json& m = root["model"];
    if (!m.is_string()) throw DataError("model: expected \"m1\", \"m2\" or \"m3\"");
    try {
      data.model = calibration::parse_calibration_model(m.get<std::string>());
    } catch (const std::invalid_argument& e) {
      throw DataError(e.what());
    }
  }
  const json& poses = array(member(root, "poses", ""), 0, "poses");
  for (std::size_t j = 0; j < poses.size(); ++j) {
    const auto p = index("poses", j);
    calibration::PoseMeasurement m;
    m.delta_lengths = cable_vector(member(poses[j], "delta_lengths", p), cat(p, ".delta_lengths"));
    if (poses[j].contains("tensions") && !poses[j]["tensions"].is_null()) {
      m.tensions = cable_vector(poses[j]["tensions"], cat(p, ".tensions"));
    }
    data.poses.push_back(m);
  }
  data.initial = geometry(member(root, "initial", ""), "initial");
  if (root.contains("fixed")) {
    const json& f = array(root["fixed"], 0, "fixed");
    data.fixed.clear();
    for (std::size_t k = 0; k < f.size(); ++k) {
      if (!f[k].is_string()) throw DataError(cat(index("fixed", k), ": expected a name like \"A2x\""));
      try {
        data.fixed.push_back(calibration::parse_exit_coordinate(f[k].get<std::string>(), index("fixed", k)));
      } catch (const std::invalid_argument& e) {
        throw DataError(e.what());
      }
    }
  }
  if (root.contains("truth") && !root["truth"].is_null()) data.truth = geometry(root["truth"], "truth");
  return data;
}

inline json data_json(const calibration::SelfCalibrationData& data) {
  json poses = json::array();
  for (const auto& m : data.poses) {
    json p = {{"delta_lengths", vector_json(m.delta_lengths)}};
    if (m.tensions) p["tensions"] = vector_json(*m.tensions);
    poses.push_back(p);
  }
  json fixed = json::array();
  for (const auto& c : data.fixed) fixed.push_back(calibration::to_string(c));
  json out = {{"model", calibration::to_string(data.model)},
              {"poses", poses},
              {"initial", geometry_json(data.initial)},
              {"fixed", fixed}};
  if (data.truth) out["truth"] = geometry_json(*data.truth);
  return out;
}

// Friction sweeps by motor index 0..7 (motors absent from the file stay empty).
inline std::map<int, std::vector<calibration::FrictionSample>> read_friction(const std::string& path) {
  std::map<int, std::vector<calibration::FrictionSample>> out;
  const auto motor_index = [&](double m, const std::string& where) {
    if (m != std::floor(m) || m < 1 || m > kCableCount) {
      throw DataError(cat(where, ": motor = ", std::to_string(m), ", expected 1..8"));
    }
    return static_cast<int>(m) - 1;
  };
  if (path.size() >= 4 && path.substr(path.size() - 4) == ".csv") {
    std::ifstream in(path);
    if (!in) throw CommandFailure(cat(path, ": cannot open"), 1);
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty() || line[0] == '#') continue;
      if (line_no == 1 && line.find("motor") != std::string::npos) continue;  // header
      std::stringstream ss(line);
      std::string a, b, c;
      const auto where = cat(path, ":", std::to_string(line_no));
      if (!std::getline(ss, a, ',') || !std::getline(ss, b, ',') || !std::getline(ss, c)) {
        throw DataError(cat(where, ": expected motor,speed,torque"));
      }
      try {
        const int m = motor_index(std::stod(a), where);
        const double speed = std::stod(b), torque = std::stod(c);
        if (!std::isfinite(speed) || !std::isfinite(torque)) throw DataError(cat(where, ": not finite"));
        out[m].push_back({speed, torque});
      } catch (const std::logic_error&) {
        throw DataError(cat(where, ": expected motor,speed,torque numbers"));
      }
    }
    return out;
  }
  const json root = read_json_file(path);
  const json& motors = array(member(root, "motors", ""), 0, "motors");
  for (std::size_t k = 0; k < motors.size(); ++k) {
    const auto p = index("motors", k);
    const int m = motor_index(number(member(motors[k], "motor", p), cat(p, ".motor")), cat(p, ".motor"));
    const json& samples = array(member(motors[k], "samples", p), 0, cat(p, ".samples"));
    for (std::size_t s = 0; s < samples.size(); ++s) {
      const auto q = index(cat(p, ".samples"), s);
      array(samples[s], 2, q);
      out[m].push_back({number(samples[s][0], index(q, 0)), number(samples[s][1], index(q, 1))});
    }
  }
  return out;
}

}  // namespace cdpr::tools::calibration_json
