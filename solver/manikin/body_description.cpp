#include "solver/manikin/body_description.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "solver/manikin/data.hpp"
#include "solver/manikin/internal/helpers.hpp"
#include "solver/manikin/kinematics.hpp"

namespace marionette::manikin {

namespace {

using json = nlohmann::json;

// Internal only: thrown by the JSON helpers, caught in parse_body_description.
struct DescriptionError {
  std::string message;
};

using internal::in_quotes;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw DescriptionError{where.empty() ? what : where + ": " + what};
}

const json& require(const json& object, const char* key, const std::string& where) {
  if (!object.is_object()) fail(where, "expected an object");
  const auto it = object.find(key);
  if (it == object.end()) fail(where, std::string("missing key '") + key + "'");
  return *it;
}

double number_of(const json& v, const std::string& where) {
  if (!v.is_number()) fail(where, "expected a number, got " + std::string(v.type_name()));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(where, "number is not finite");
  return d;
}

double number_at(const json& object, const char* key, const std::string& where) {
  return number_of(require(object, key, where), where + "." + key);
}

std::string string_of(const json& v, const std::string& where) {
  if (!v.is_string()) fail(where, "expected a string, got " + std::string(v.type_name()));
  return v.get<std::string>();
}

Quantity quantity_of(const json& v, const std::string& where) {
  Quantity q;
  if (v.is_number()) {
    q.number = number_of(v, where);
  } else if (v.is_string()) {
    q.is_number = false;
    q.text = v.get<std::string>();
    if (q.text.empty()) fail(where, "empty expression");
  } else {
    fail(where, "expected a number or an expression string, got " + std::string(v.type_name()));
  }
  return q;
}

Vector3Quantity vector_quantity_of(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) fail(where, "expected an array of 3 numbers or expressions");
  Vector3Quantity out;
  for (std::size_t i = 0; i < 3; ++i) out[i] = quantity_of(v[i], where + "[" + std::to_string(i) + "]");
  return out;
}

Eigen::Vector3d vector_of(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) fail(where, "expected an array of 3 numbers");
  return {number_of(v[0], where + "[0]"), number_of(v[1], where + "[1]"), number_of(v[2], where + "[2]")};
}

SexTable sex_table_of(const json& j, const std::string& where) {
  SexTable t;
  t.reference_stature = number_at(j, "reference_stature", where);
  t.reference_mass = number_at(j, "reference_mass", where);
  if (!(t.reference_stature > 0.0) || !(t.reference_mass > 0.0))
    fail(where, "reference stature and mass must be positive");
  const json& segments = require(j, "segments", where);
  if (!segments.is_object()) fail(where + ".segments", "expected an object");
  for (const auto& [name, s] : segments.items()) {
    const std::string w = where + ".segments." + name;
    SegmentParameters p;
    if (s.contains("endpoints")) p.endpoints = string_of(s["endpoints"], w + ".endpoints");
    p.length = number_at(s, "length", w);
    p.mass_fraction = number_at(s, "mass_fraction", w);
    p.com_fraction = number_at(s, "com_fraction", w);
    if (!(p.length > 0.0)) fail(w, "length must be positive");
    if (s.contains("length_from_survey")) {
      const std::string ws = w + ".length_from_survey";
      const json& survey = s["length_from_survey"];
      const double length = number_at(survey, "length", ws), stature = number_at(survey, "stature", ws);
      if (!(length > 0.0) || !(stature > length)) fail(ws, "expected 0 < length < stature (both in m)");
      p.stature_fraction = length / stature;
    }
    if (p.mass_fraction < 0.0 || p.mass_fraction > 1.0) fail(w, "mass_fraction must be in [0, 1]");
    if (p.com_fraction < 0.0 || p.com_fraction > 1.0) fail(w, "com_fraction must be in [0, 1]");
    t.segments.emplace(name, p);
  }
  return t;
}

double degrees(const json& object, const char* key, const std::string& where) {
  return number_at(object, key, where) * std::numbers::pi / 180.0;
}

// The file's format and version, its name and the anthropometric tables.
void parse_header(const json& root, BodyDescription& d) {
  const std::string fmt = string_of(require(root, "format", ""), "format");
  if (fmt != "marionette.manikin") fail("format", "expected 'marionette.manikin', got " + in_quotes(fmt));
  const double version = number_at(root, "version", "");
  if (version != 1.0) fail("version", "unsupported version " + std::to_string(version) + " (expected 1)");
  if (root.contains("name")) d.name = string_of(root["name"], "name");

  const json& anthropometry = require(root, "anthropometry", "");
  d.male = sex_table_of(require(anthropometry, "male", "anthropometry"), "anthropometry.male");
  d.female = sex_table_of(require(anthropometry, "female", "anthropometry"), "anthropometry.female");
  for (const auto& [name, p] : d.male.segments)
    if (!d.female.segments.contains(name))
      fail("anthropometry.female.segments",
           "segment " + in_quotes(name) + " is in the male table but not the female one");
  for (const auto& [name, p] : d.female.segments)
    if (!d.male.segments.contains(name))
      fail("anthropometry.male.segments",
           "segment " + in_quotes(name) + " is in the female table but not the male one");
}

// "proportions" and "constants": name -> number (optional).
void read_map(const json& root, const char* key, std::map<std::string, double, std::less<>>& out) {
  if (!root.contains(key)) return;
  const json& values = require(root[key], "values", key);
  if (!values.is_object()) fail(std::string(key) + ".values", "expected an object");
  for (const auto& [name, v] : values.items()) out[name] = number_of(v, std::string(key) + ".values." + name);
}

void parse_strengths(const json& root, BodyDescription& d) {
  const json& strengths = require(root, "strengths", "");
  if (strengths.contains("gravity")) d.strength_gravity = number_at(strengths, "gravity", "strengths");
  const json& strength_values = require(strengths, "values", "strengths");
  if (!strength_values.is_object()) fail("strengths.values", "expected an object");
  for (const auto& [name, s] : strength_values.items()) {
    const std::string w = "strengths.values." + name;
    StrengthCoefficient c;
    c.male = number_at(s, "male", w);
    c.female = number_at(s, "female", w);
    if (s.contains("source")) c.source = string_of(s["source"], w + ".source");
    if (s.contains("sd_male")) c.sd_male = number_at(s, "sd_male", w);
    if (s.contains("sd_female")) c.sd_female = number_at(s, "sd_female", w);
    if ((s.contains("sd_male") && !(c.sd_male > 0.0)) || (s.contains("sd_female") && !(c.sd_female > 0.0)))
      fail(w, "strength standard deviations must be positive (leave them out where none is published)");
    if (!(c.male > 0.0) || !(c.female > 0.0)) fail(w, "strength coefficients must be positive");
    d.strengths.emplace(name, c);
  }
}

// The exterior root's joint and link names: defaults unless the file names them.
void parse_exterior_root(const json& root, BodyDescription& d) {
  d.exterior_joint_names = {"root_x", "root_y", "root_z", "root_yaw", "root_pitch", "root_roll"};
  d.exterior_link_names = {"exterior_x", "exterior_y", "exterior_z", "exterior_yaw", "exterior_pitch"};
  if (root.contains("exterior_root")) {
    const json& ext = root["exterior_root"];
    const json& joints = require(ext, "joints", "exterior_root");
    const json& links = require(ext, "links", "exterior_root");
    if (!joints.is_array() || joints.size() != 6) fail("exterior_root.joints", "expected 6 joint names");
    if (!links.is_array() || links.size() != 5) fail("exterior_root.links", "expected 5 link names");
    for (std::size_t i = 0; i < 6; ++i) d.exterior_joint_names[i] = string_of(joints[i], "exterior_root.joints");
    for (std::size_t i = 0; i < 5; ++i) d.exterior_link_names[i] = string_of(links[i], "exterior_root.links");
  }
}

// Joint ji of link `w` (an interior, revolute joint).
JointDescription parse_joint(const json& jj, std::size_t ji, const std::string& w, const BodyDescription& d,
                             std::set<std::string>& joint_names) {
  JointDescription jd;
  jd.name = string_of(require(jj, "name", w + ".joints[" + std::to_string(ji) + "]"), w + ".joints.name");
  const std::string jw = w + ": joint " + in_quotes(jd.name);
  if (!joint_names.insert(jd.name).second) fail(jw, "duplicate joint name");
  if (jj.contains("type") && string_of(jj["type"], jw + ".type") != "revolute")
    fail(jw, "interior joints must be revolute");
  jd.axis = vector_of(require(jj, "axis", jw), jw + ".axis");
  if (jd.axis.norm() < 1e-9) fail(jw, "axis must be non-zero");
  jd.axis.normalize();
  jd.lower = degrees(jj, "min", jw);
  jd.upper = degrees(jj, "max", jw);
  jd.neutral = degrees(jj, "neutral", jw);
  if (jd.lower > jd.upper) {
    std::ostringstream s;
    s << "limits min " << number_at(jj, "min", jw) << " deg > max " << number_at(jj, "max", jw) << " deg";
    fail(jw, s.str());
  }
  if (jd.neutral < jd.lower || jd.neutral > jd.upper) fail(jw, "neutral outside [min, max]");
  const json& strength = require(jj, "strength", jw);
  if (!strength.is_array() || strength.size() != 2)
    fail(jw + ".strength", "expected [positive-direction key, negative-direction key]");
  jd.strength_positive = string_of(strength[0], jw + ".strength[0]");
  jd.strength_negative = string_of(strength[1], jw + ".strength[1]");
  for (const std::string* key : {&jd.strength_positive, &jd.strength_negative})
    if (!d.strengths.contains(*key)) fail(jw, "unknown strength " + in_quotes(*key) + " (not in strengths.values)");
  return jd;
}

// Link li (the first is the interior root) with its joints, mass and capsule.
LinkDescription parse_link(const json& lj, std::size_t li, const BodyDescription& d, std::set<std::string>& link_names,
                           std::set<std::string>& joint_names) {
  LinkDescription l;
  l.name =
      string_of(require(lj, "name", "links[" + std::to_string(li) + "]"), "links[" + std::to_string(li) + "].name");
  const std::string w = "link " + in_quotes(l.name);
  if (!link_names.insert(l.name).second) fail(w, "duplicate link name");
  const json& parent = require(lj, "parent", w);
  if (li == 0) {
    if (!parent.is_null()) fail(w, "the first link is the interior root and must have \"parent\": null");
  } else {
    l.parent = string_of(parent, w + ".parent");
    if (!link_names.contains(l.parent) || l.parent == l.name)
      fail(w, "parent " + in_quotes(l.parent) + " is not a link defined before it");
  }
  const json& joints = require(lj, "joints", w);
  if (!joints.is_array()) fail(w + ".joints", "expected an array");
  if (li == 0 && !joints.empty()) fail(w, "the interior root is carried by the exterior root and has no joints");
  if (li > 0 && joints.empty()) fail(w, "needs at least one joint");
  if (li > 0) l.origin = vector_quantity_of(require(lj, "origin", w), w + ".origin");
  for (std::size_t ji = 0; ji < joints.size(); ++ji) l.joints.push_back(parse_joint(joints[ji], ji, w, d, joint_names));
  if (lj.contains("mass")) {
    const json& m = lj["mass"];
    l.has_mass = true;
    l.segment = string_of(require(m, "segment", w + ".mass"), w + ".mass.segment");
    if (!d.male.segments.contains(l.segment)) fail(w + ".mass", "unknown segment " + in_quotes(l.segment));
    l.share = m.contains("share") ? quantity_of(m["share"], w + ".mass.share") : Quantity{};
    if (!m.contains("share")) l.share.number = 1.0;
    l.com = vector_quantity_of(require(m, "com", w + ".mass"), w + ".mass.com");
  }
  if (lj.contains("capsule")) {
    const json& c = lj["capsule"];
    l.has_capsule = true;
    l.capsule_from = vector_quantity_of(require(c, "from", w + ".capsule"), w + ".capsule.from");
    l.capsule_to = vector_quantity_of(require(c, "to", w + ".capsule"), w + ".capsule.to");
    l.capsule_radius = number_at(c, "radius", w + ".capsule");
    if (!(l.capsule_radius > 0.0)) fail(w + ".capsule", "radius must be positive");
  }
  return l;
}

// Frame fi: its link, position, axes, contact rectangle.
FrameDescription parse_frame(const json& fj, std::size_t fi, const std::set<std::string>& link_names,
                             std::set<std::string>& frame_names) {
  FrameDescription f;
  f.name = string_of(require(fj, "name", "frames[" + std::to_string(fi) + "]"), "frames.name");
  const std::string w = "frame " + in_quotes(f.name);
  if (!frame_names.insert(f.name).second) fail(w, "duplicate frame name");
  f.link = string_of(require(fj, "link", w), w + ".link");
  if (!link_names.contains(f.link)) fail(w, "unknown link " + in_quotes(f.link));
  f.position = vector_quantity_of(require(fj, "position", w), w + ".position");
  if (fj.contains("axes")) {
    const json& axes = fj["axes"];
    f.axes.col(0) = vector_of(require(axes, "x", w + ".axes"), w + ".axes.x");
    f.axes.col(1) = vector_of(require(axes, "y", w + ".axes"), w + ".axes.y");
    f.axes.col(2) = vector_of(require(axes, "z", w + ".axes"), w + ".axes.z");
    if (!(f.axes.transpose() * f.axes).isIdentity(1e-9) || std::abs(f.axes.determinant() - 1.0) > 1e-9)
      fail(w + ".axes", "axes must be orthonormal and right-handed");
  }
  if (fj.contains("contact_rectangle")) {
    const json& c = fj["contact_rectangle"];
    f.has_contact = true;
    for (const char* key : {"x", "y"}) {
      const json& range = require(c, key, w + ".contact_rectangle");
      if (!range.is_array() || range.size() != 2) fail(w + ".contact_rectangle." + key, "expected [min, max]");
      auto& target = key[0] == 'x' ? f.contact_x : f.contact_y;
      target[0] = quantity_of(range[0], w + ".contact_rectangle." + key);
      target[1] = quantity_of(range[1], w + ".contact_rectangle." + key);
    }
  }
  if (fj.contains("stands_on_floor")) {
    if (!fj["stands_on_floor"].is_boolean()) fail(w + ".stands_on_floor", "expected true or false");
    f.stands_on_floor = fj["stands_on_floor"].get<bool>();
  }
  return f;
}

// Family member `name`: sex, stature, mass (a valid subject).
FamilyMember parse_family_member(const std::string& name, const json& m) {
  const std::string w = "family " + in_quotes(name);
  FamilyMember member;
  member.name = name;
  const std::string sex = string_of(require(m, "sex", w), w + ".sex");
  if (sex == "male")
    member.subject.sex = Sex::Male;
  else if (sex == "female")
    member.subject.sex = Sex::Female;
  else
    fail(w, "sex must be 'male' or 'female', got " + in_quotes(sex));
  member.subject.stature = number_at(m, "stature", w);
  member.subject.mass = number_at(m, "mass", w);
  const Result<Subject> valid = validate_subject(member.subject);
  if (!valid) fail(w, valid.error().message);
  return member;
}

BodyDescription parse(const json& root, const std::string& origin) {
  BodyDescription d;
  d.origin = origin;
  parse_header(root, d);
  read_map(root, "proportions", d.proportions);
  read_map(root, "constants", d.constants);
  parse_strengths(root, d);
  parse_exterior_root(root, d);

  const json& links = require(root, "links", "");
  if (!links.is_array() || links.empty()) fail("links", "expected a non-empty array");
  std::set<std::string> link_names, joint_names;
  for (std::size_t li = 0; li < links.size(); ++li)
    d.links.push_back(parse_link(links[li], li, d, link_names, joint_names));

  const json& frames = require(root, "frames", "");
  if (!frames.is_array()) fail("frames", "expected an array");
  std::set<std::string> frame_names;
  for (std::size_t fi = 0; fi < frames.size(); ++fi)
    d.frames.push_back(parse_frame(frames[fi], fi, link_names, frame_names));

  const json& families = require(root, "families", "");
  const json& members = require(families, "members", "families");
  if (!members.is_object() || members.empty()) fail("families.members", "expected a non-empty object");
  for (const auto& [name, m] : members.items()) {
    d.families.push_back(parse_family_member(name, m));
  }
  d.default_family =
      families.contains("default") ? string_of(families["default"], "families.default") : d.families.front().name;
  if (d.family(d.default_family) == nullptr) fail("families.default", "unknown family " + in_quotes(d.default_family));
  return d;
}

Result<double> evaluate(const Quantity& q, const Variables& vars, const std::string& where) {
  if (q.is_number) return q.number;
  Result<double> r = evaluate_expression(q.text, vars);
  if (!r) return Error{where + ": " + r.error().message};
  return r;
}

Result<Eigen::Vector3d> evaluate(const Vector3Quantity& q, const Variables& vars, const std::string& where) {
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < 3; ++i) {
    Result<double> r = evaluate(q[i], vars, where);
    if (!r) return r.error();
    v[static_cast<Eigen::Index>(i)] = r.value();
  }
  return v;
}

}  // namespace

const FamilyMember* BodyDescription::family(std::string_view name) const {
  for (const auto& f : families)
    if (f.name == name) return &f;
  return nullptr;
}

std::vector<std::string> BodyDescription::family_names() const {
  std::vector<std::string> names;
  for (const auto& f : families) names.push_back(f.name);
  return names;
}

Result<Subject> validate_subject(const Subject& subject) {
  std::ostringstream s;
  if (!std::isfinite(subject.stature) || subject.stature < 0.9 || subject.stature > 2.5) {
    s << "stature " << subject.stature << " m is outside the supported range [0.9, 2.5] m";
    return Error{s.str()};
  }
  if (!std::isfinite(subject.mass) || subject.mass < 25.0 || subject.mass > 250.0) {
    s << "body mass " << subject.mass << " kg is outside the supported range [25, 250] kg";
    return Error{s.str()};
  }
  const double bmi = subject.mass / (subject.stature * subject.stature);
  if (bmi < 12.0 || bmi > 60.0) {
    s << "body mass " << subject.mass << " kg at stature " << subject.stature << " m gives BMI " << bmi
      << " kg/m^2, outside [12, 60]";
    return Error{s.str()};
  }
  return subject;
}

Variables anthropometric_variables(const BodyDescription& d, const Subject& subject) {
  const SexTable& table = d.table(subject.sex);
  const double s = subject.stature / table.reference_stature;
  Variables v;
  v["stature"] = subject.stature;
  for (const auto& [name, p] : table.segments) {
    const double length = p.stature_fraction > 0.0 ? p.stature_fraction * subject.stature : p.length * s;
    v[name] = length;
    v[name + ".length"] = length;
    v[name + ".com"] = p.com_fraction * length;
    v[name + ".com_fraction"] = p.com_fraction;
    v[name + ".mass_fraction"] = p.mass_fraction;
  }
  for (const auto& [name, fraction] : d.proportions) v[name] = fraction * subject.stature;
  for (const auto& [name, value] : d.constants) v[name] = value;
  return v;
}

Result<BodyDescription> parse_body_description(std::string_view json_text, std::string_view origin) {
  const std::string where(origin);
  json root;
  try {
    root = json::parse(json_text.begin(), json_text.end());
  } catch (const json::parse_error& e) {
    return Error{where + ": malformed JSON: " + e.what()};
  }
  BodyDescription d;
  try {
    d = parse(root, where);
  } catch (const DescriptionError& e) {
    return Error{where + ": " + e.message};
  } catch (const json::exception& e) {
    return Error{where + ": " + e.what()};
  }
  // Full validation: build both reference subjects (expressions, mass fractions, tree checks).
  for (const Sex sex : {Sex::Male, Sex::Female}) {
    const SexTable& t = d.table(sex);
    Subject reference{sex, t.reference_stature, t.reference_mass};
    Result<ManikinModel> m = build_manikin(d, reference, "reference");
    if (!m) return Error{where + ": " + std::string(to_string(sex)) + " reference subject: " + m.error().message};
  }
  return d;
}

Result<BodyDescription> load_body_description(const std::filesystem::path& path) {
  std::filesystem::path file = path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) file = path / "manikin.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) return Error{"cannot open manikin description " + in_quotes(file.string())};
  std::ostringstream text;
  text << in.rdbuf();
  return parse_body_description(text.str(), file.string());
}

namespace {

// build_manikin's state: the description, the subject's scale factors and the ModelSpec being
// filled, link by link.
struct SpecBuilder {
  const BodyDescription& d;
  const Subject& subject;
  const SexTable& table;
  const Variables vars;
  const double scale, mass_ratio, radius_factor;
  const bool male;
  const double strength_scale;
  ModelSpec spec;
  std::map<std::string, int, std::less<>> body_index;  // body link name -> index of its link
  std::vector<double> mass_fraction = std::vector<double>(static_cast<std::size_t>(kExteriorDof), 0.0);
  double fraction_sum = 0.0;

  SpecBuilder(const BodyDescription& description, const Subject& s)
      : d(description),
        subject(s),
        table(description.table(s.sex)),
        vars(anthropometric_variables(description, s)),
        scale(s.stature / table.reference_stature),
        mass_ratio(s.mass / table.reference_mass),
        radius_factor(s.stature * std::sqrt(mass_ratio / (scale * scale * scale))),
        male(s.sex == Sex::Male),
        strength_scale(s.mass * description.strength_gravity * s.stature) {}

  void exterior_root() {
    static const Eigen::Vector3d kAxes[6] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                             Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ(),
                                             Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
    for (int i = 0; i < kExteriorDof; ++i) {
      JointSpec j;
      j.link_name = i < kExteriorDof - 1 ? d.exterior_link_names[static_cast<std::size_t>(i)] : d.links[0].name;
      j.joint_name = d.exterior_joint_names[static_cast<std::size_t>(i)];
      j.parent = i - 1;
      j.type = i < 3 ? JointType::Prismatic : JointType::Revolute;
      j.axis = kAxes[i];
      spec.joints.push_back(j);
    }
    body_index[d.links[0].name] = kExteriorDof - 1;
  }

  // The joints of a link after the root, one model link per joint: the index of the last.
  Result<int> joints_of(const LinkDescription& l, const std::string& w) {
    const auto parent = body_index.find(l.parent);
    if (parent == body_index.end()) return Error{w + ": unknown parent " + in_quotes(l.parent)};
    Result<Eigen::Vector3d> origin = evaluate(l.origin, vars, w + ".origin");
    if (!origin) return origin.error();
    int previous = parent->second;
    for (std::size_t k = 0; k < l.joints.size(); ++k) {
      const JointDescription& jd = l.joints[k];
      JointSpec j;
      j.joint_name = jd.name;
      j.link_name = k + 1 == l.joints.size() ? l.name : jd.name + "_link";
      j.parent = previous;
      j.type = JointType::Revolute;
      j.axis = jd.axis;
      if (k == 0) j.placement_translation = origin.value();
      j.lower = jd.lower;
      j.upper = jd.upper;
      j.neutral = jd.neutral;
      const auto& pos = d.strengths.find(jd.strength_positive);
      const auto& neg = d.strengths.find(jd.strength_negative);
      if (pos == d.strengths.end() || neg == d.strengths.end())
        return Error{w + ": joint " + in_quotes(jd.name) + ": unknown strength key"};
      j.strength_positive = (male ? pos->second.male : pos->second.female) * strength_scale;
      j.strength_negative = (male ? neg->second.male : neg->second.female) * strength_scale;
      j.strength_sd_positive = (male ? pos->second.sd_male : pos->second.sd_female) * strength_scale;
      j.strength_sd_negative = (male ? neg->second.sd_male : neg->second.sd_female) * strength_scale;
      previous = static_cast<int>(spec.joints.size());
      spec.joints.push_back(std::move(j));
      mass_fraction.push_back(0.0);
    }
    return previous;
  }

  // A description link: its joints, its mass (on the link `index` that carries it), its capsule.
  std::optional<Error> link(std::size_t li) {
    const LinkDescription& l = d.links[li];
    const std::string w = "link " + in_quotes(l.name);
    int index = kExteriorDof - 1;
    if (li > 0) {
      Result<int> last = joints_of(l, w);
      if (!last) return last.error();
      index = last.value();
      body_index[l.name] = index;
    }
    if (l.has_mass) {
      const auto seg = table.segments.find(l.segment);
      if (seg == table.segments.end()) return Error{w + ": unknown segment " + in_quotes(l.segment)};
      Result<double> share = evaluate(l.share, vars, w + ".mass.share");
      if (!share) return share.error();
      if (share.value() < 0.0 || share.value() > 1.0) {
        std::ostringstream s;
        s << w << ".mass.share: " << share.value() << " is outside [0, 1]";
        return Error{s.str()};
      }
      Result<Eigen::Vector3d> com = evaluate(l.com, vars, w + ".mass.com");
      if (!com) return com.error();
      const double fraction = seg->second.mass_fraction * share.value();
      mass_fraction[static_cast<std::size_t>(index)] = fraction;
      fraction_sum += fraction;
      spec.joints[static_cast<std::size_t>(index)].com = com.value();
    }
    if (l.has_capsule) {
      Result<Eigen::Vector3d> a = evaluate(l.capsule_from, vars, w + ".capsule.from");
      if (!a) return a.error();
      Result<Eigen::Vector3d> b = evaluate(l.capsule_to, vars, w + ".capsule.to");
      if (!b) return b.error();
      spec.capsules.push_back(Capsule{index, a.value(), b.value(), l.capsule_radius * radius_factor});
    }
    return std::nullopt;
  }

  // The link masses from their fractions, normalised so that they add up to the body mass exactly.
  std::optional<Error> masses() {
    if (std::abs(fraction_sum - 1.0) > 0.01) {
      std::ostringstream s;
      s << "mass fractions of the links sum to " << fraction_sum << ", expected 1 (within 0.01)";
      return Error{s.str()};
    }
    for (std::size_t i = 0; i < spec.joints.size(); ++i)
      spec.joints[i].mass = subject.mass * mass_fraction[i] / fraction_sum;
    return std::nullopt;
  }

  // A frame with its contact rectangle; `floor_frames` collects those that stand on the floor.
  std::optional<Error> frame(const FrameDescription& fd, std::vector<int>& floor_frames) {
    const std::string w = "frame " + in_quotes(fd.name);
    const auto link = body_index.find(fd.link);
    if (link == body_index.end()) return Error{w + ": unknown link " + in_quotes(fd.link)};
    Result<Eigen::Vector3d> position = evaluate(fd.position, vars, w + ".position");
    if (!position) return position.error();
    const int f = static_cast<int>(spec.frames.size());
    spec.frames.push_back(FrameSpec{fd.name, link->second, fd.axes, position.value()});
    if (fd.has_contact) {
      double v[4];
      const Quantity* q[4] = {&fd.contact_x[0], &fd.contact_x[1], &fd.contact_y[0], &fd.contact_y[1]};
      for (int i = 0; i < 4; ++i) {
        Result<double> r = evaluate(*q[i], vars, w + ".contact_rectangle");
        if (!r) return r.error();
        v[i] = r.value();
      }
      spec.contacts.push_back(ContactRectangle{f, v[0], v[1], v[2], v[3]});
    }
    if (fd.stands_on_floor) floor_frames.push_back(f);
    return std::nullopt;
  }
};

// The lowest point of the floor frames' contact rectangles (or origins) in the neutral posture.
double lowest_floor_point(const ManikinModel& m, const std::vector<int>& floor_frames) {
  ManikinData data(m);
  forward_kinematics(m, data, m.neutral_configuration());
  double lowest = kInfinity;
  for (const int f : floor_frames) {
    const auto uf = static_cast<std::size_t>(f);
    const ContactRectangle* c = m.contact_of_frame(f);
    if (c == nullptr) {
      lowest = std::min(lowest, data.frame_position[uf].z());
      continue;
    }
    for (const double x : {c->x_min, c->x_max})
      for (const double y : {c->y_min, c->y_max})
        lowest = std::min(lowest, (data.frame_position[uf] + data.frame_rotation[uf] * Eigen::Vector3d(x, y, 0)).z());
  }
  return lowest;
}

}  // namespace

Result<ManikinModel> build_manikin(const BodyDescription& d, const Subject& subject, std::string model_name) {
  if (Result<Subject> valid = validate_subject(subject); !valid) return valid.error();
  if (d.links.empty()) return Error{"description has no links"};
  SpecBuilder b(d, subject);
  b.spec.name = std::move(model_name);
  b.spec.subject = subject;
  b.exterior_root();
  for (std::size_t li = 0; li < d.links.size(); ++li)
    if (std::optional<Error> e = b.link(li)) return *e;
  if (std::optional<Error> e = b.masses()) return *e;
  std::vector<int> floor_frames;
  for (const FrameDescription& fd : d.frames)
    if (std::optional<Error> e = b.frame(fd, floor_frames)) return *e;

  // Standing height: the lowest point of the floor frames on z = 0.
  Result<ManikinModel> provisional = ManikinModel::create(b.spec);
  if (!provisional) return provisional.error();
  if (!floor_frames.empty()) b.spec.joints[2].neutral = -lowest_floor_point(provisional.value(), floor_frames);
  return ManikinModel::create(std::move(b.spec));
}

Result<ManikinModel> build_family_member(const BodyDescription& d, std::string_view family) {
  const FamilyMember* member = d.family(family);
  if (member == nullptr) {
    std::string message = "unknown manikin family " + in_quotes(family);
    const std::string suggestion = closest_name(family, d.family_names());
    if (!suggestion.empty()) message += "; did you mean " + in_quotes(suggestion) + "?";
    return Error{message};
  }
  Result<ManikinModel> m = build_manikin(d, member->subject, member->name);
  if (!m) return Error{"family " + in_quotes(family) + ": " + m.error().message};
  return m;
}

Result<ManikinModel> load_manikin(const std::filesystem::path& path, std::string_view family) {
  Result<BodyDescription> d = load_body_description(path);
  if (!d) return d.error();
  return build_family_member(d.value(), family);
}

Result<ManikinModel> load_manikin(const std::filesystem::path& path, const Subject& subject) {
  Result<BodyDescription> d = load_body_description(path);
  if (!d) return d.error();
  return build_manikin(d.value(), subject);
}

}  // namespace marionette::manikin
