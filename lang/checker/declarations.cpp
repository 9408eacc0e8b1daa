// Declarations of the scene: their properties against the schema (schema.cpp), the forms of
// materials and surfaces, cables with their segments and clips, clip groups.
#include "lang/checker/internal/checker.hpp"

#include <algorithm>
#include <filesystem>

#include "lang/limits.hpp"
#include "lang/units.hpp"

namespace marionette::lang::check {

namespace {

// "DECL is missing the property ...", unless a syntax error cut the declaration short: the
// property may be what the error swallowed, and the syntax error is the one to fix.
void missing_property(CheckContext& ctx, const ast::Declaration& decl, std::string message) {
  if (decl.incomplete) return;
  ctx.diags.error("missing-property", decl.name.range, std::move(message));
}

PropertyMap collect_properties(CheckContext& ctx, const ast::Declaration& decl);
std::string decl_title(const ast::Declaration& decl);
void check_declaration(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym);
bool misspelt_as_unknown_property(CheckContext& ctx, const ast::Declaration& decl, std::string_view name);
void check_init(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const std::string& title);
void check_property(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const ast::Property& prop,
                    const PropSpec& spec);
void check_mesh_file(CheckContext& ctx, const ast::Expr& e, const ConstValue& file);
void check_manikin_model(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props);
void check_material(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props,
                    const std::string& title);
void check_surface(CheckContext& ctx, const ast::Declaration& decl, const PropertyMap& props, const std::string& title);
void check_cable(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props,
                 const std::string& title);
PropertyMap collect_properties_quiet(const ast::Declaration& decl);
void check_clip_group(CheckContext& ctx, const ast::Declaration& decl, const PropertyMap& props,
                      const std::string& title);

}  // namespace

void check_declaration_stmt(CheckContext& ctx, const ast::Declaration& decl) {
  Symbol* sym = const_cast<Symbol*>(ctx.program.symbol_of(&decl));
  if (sym == nullptr) return;
  ctx.current_decl = sym;
  check_declaration(ctx, decl, *sym);
  ctx.current_decl = nullptr;
}

namespace {
// The properties of a declaration by name; repeated ones are reported.
PropertyMap collect_properties(CheckContext& ctx, const ast::Declaration& decl) {
  PropertyMap props;
  for (const auto& prop : decl.properties) {
    auto [it, inserted] = props.emplace(prop.name.name, &prop);
    if (!inserted) {
      auto& diag = ctx.diags.error("duplicate-property", prop.name.range,
                                   "property " + quote_name(prop.name.name) + " is given twice");
      diag.notes.push_back({"first given here", it->second->name.range});
    }
  }
  return props;
}

std::string decl_title(const ast::Declaration& decl) {
  if (decl.decl_kind == DeclKind::floor) return "the floor";
  std::string kind = ast::decl_kind_name(decl.decl_kind);
  std::replace(kind.begin(), kind.end(), '_', ' ');
  return kind + " " + quote_name(decl.name.name);
}

void check_declaration(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym) {
  auto props = collect_properties(ctx, decl);
  const std::string title = decl_title(decl);
  const auto& specs = prop_specs(decl.decl_kind);

  // `= EXPR`
  check_init(ctx, decl, sym, title);

  for (const auto& prop : decl.properties) {
    const PropSpec* spec = find_spec(decl.decl_kind, prop.name.name);
    if (spec == nullptr) continue;                    // the parser reported unknown properties
    if (props.at(prop.name.name) != &prop) continue;  // a repeated property: checked once
    check_property(ctx, decl, sym, prop, *spec);
  }

  const bool overrides = decl.init != nullptr;  // `= base(...)`: properties are optional overrides
  for (const auto& spec : specs) {
    if (!spec.required || props.count(spec.name)) continue;
    if (overrides && (decl.decl_kind == DeclKind::manikin_model || decl.decl_kind == DeclKind::material)) continue;
    if (decl.decl_kind == DeclKind::segment && std::string_view(spec.name) == "material") continue;
    if (misspelt_as_unknown_property(ctx, decl, spec.name)) continue;  // the parser's did-you-mean says it
    missing_property(ctx, decl, title + " is missing the property " + quote_name(spec.name));
  }

  switch (decl.decl_kind) {
    case DeclKind::manikin_model: check_manikin_model(ctx, decl, sym, props); break;
    case DeclKind::material: check_material(ctx, decl, sym, props, title); break;
    case DeclKind::surface: check_surface(ctx, decl, props, title); break;
    case DeclKind::cable: check_cable(ctx, decl, sym, props, title); break;
    case DeclKind::clip_group: check_clip_group(ctx, decl, props, title); break;
    case DeclKind::floor:
      if (decl.name.name != "z")
        ctx.diags.error("invalid-floor", decl.name.range,
                        "the floor is declared as 'floor z = HEIGHT', not with " + quote_name(decl.name.name));
      break;
    default: break;
  }
}

// Whether an unknown property of `decl` (reported by the parser with a did-you-mean) is most
// likely a misspelling of `name`.
bool misspelt_as_unknown_property(CheckContext& ctx, const ast::Declaration& decl, std::string_view name) {
  std::vector<std::string> names;
  for (const auto& spec : prop_specs(decl.decl_kind)) names.emplace_back(spec.name);
  for (const auto& prop : decl.properties)
    if (find_spec(decl.decl_kind, prop.name.name) == nullptr && closest_match(prop.name.name, names) == name)
      return true;
  // The parser leaves unknown properties out of the tree; its diagnostic says what it suggested.
  const std::string tail = "did you mean " + quote_name(name) + "?";
  for (const auto& d : ctx.diags.diagnostics()) {
    if (d.code != "unknown-property" || d.range.file != decl.range.file) continue;
    if (d.range.begin < decl.range.begin || d.range.begin >= decl.range.end) continue;
    if (d.message.size() >= tail.size() && d.message.compare(d.message.size() - tail.size(), tail.size(), tail) == 0)
      return true;
  }
  return false;
}

void check_init(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const std::string& title) {
  std::optional<Expected> want;
  bool required = false;
  switch (decl.decl_kind) {
    case DeclKind::manikin:
      want = Expected::kind(TypeKind::manikin_model);
      required = true;
      break;
    case DeclKind::manikin_model: want = Expected::kind(TypeKind::manikin_model); break;
    case DeclKind::material: want = Expected::kind(TypeKind::material); break;
    case DeclKind::floor:
      want = Expected::number(Dimension::of_length());
      required = true;
      break;
    case DeclKind::path:
      want = Expected::kind(TypeKind::path);
      required = true;
      break;
    case DeclKind::frame:
      want = Expected::kind(TypeKind::frame);
      required = true;
      break;
    default: break;
  }
  if (!want) {
    if (decl.init) {
      ctx.diags.error("type-mismatch", decl.init->range,
                      "a " + std::string(ast::decl_kind_name(decl.decl_kind)) +
                          " declaration takes no '= value'; give its properties instead");
      check_expr(ctx, *decl.init);
    }
    return;
  }
  if (!decl.init) {
    if (required) {
      const std::string shape = decl.decl_kind == DeclKind::floor ? "floor z = HEIGHT"
                                                                  : std::string(ast::decl_kind_name(decl.decl_kind)) +
                                                                        " " + decl.name.name + " = ...";
      missing_property(ctx, decl, title + " needs a value: '" + shape + "'");
    }
    return;
  }
  ExprInfo info = expect_value(ctx, decl.init, *want, "the value of " + title);
  if (info.constant) sym.constant = info.constant;
  if (decl.decl_kind == DeclKind::manikin_model || decl.decl_kind == DeclKind::material) {
    if (info.symbol) {
      // Inherit what the base declares (constant properties, material form).
      for (const auto& [k, v] : info.symbol->properties) sym.properties.emplace(k, v);
      sym.material_form = info.symbol->material_form;
    }
    if (const auto* call = decl.init->as<ast::Call>()) {
      for (const auto& arg : call->args)
        if (arg.name && arg.value)
          if (const ExprInfo* ai = ctx.program.info(*arg.value); ai && ai->constant)
            sym.properties[arg.name->name] = *ai->constant;
    }
    if (const ExprInfo* ci = ctx.program.info(*decl.init); ci && decl.decl_kind == DeclKind::material) {
      (void)ci;
      if (auto it = ctx.call_forms.find(decl.init.get()); it != ctx.call_forms.end()) sym.material_form = it->second;
    }
  }
  if (decl.decl_kind == DeclKind::floor && info.constant) sym.properties["z"] = *info.constant;
}

void check_property(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const ast::Property& prop,
                    const PropSpec& spec) {
  const std::string what = "property " + quote_name(prop.name.name);
  if (spec.value == Value::flag) return;  // the parser checked the shape
  if (prop.values.empty()) return;        // the parser reported the missing value
  const ast::Expr* value = prop.values.front().get();
  switch (spec.value) {
    case Value::flag: return;
    case Value::word: return;  // validated by the parser against the allowed words
    case Value::string: {
      ExprInfo info = expect_info(ctx, check_expr(ctx, *value), value, Expected::string(), what);
      if (info.constant) sym.properties[prop.name.name] = *info.constant;
      if (decl.decl_kind == DeclKind::mesh && info.constant && info.constant->is_string())
        check_mesh_file(ctx, *value, *info.constant);
      return;
    }
    case Value::section:
      expect_info(ctx, check_expr(ctx, *value), value, Expected::kind(TypeKind::section), what);
      return;
    case Value::material:
      expect_info(ctx, check_expr(ctx, *value), value, Expected::kind(TypeKind::material), what);
      return;
    case Value::manikin_model:
      expect_info(ctx, check_expr(ctx, *value), value, Expected::kind(TypeKind::manikin_model), what);
      return;
    case Value::geometry:
      expect_info(ctx, check_expr(ctx, *value), value, Expected::kind(TypeKind::geometry), what);
      return;
    case Value::clip_list: return;  // check_clip_group
    case Value::quantity: break;
  }
  const Expected expected = spec.expected();
  ExprInfo info;
  if (expected.direction) {
    info = check_direction(ctx, value, what);
  } else if (expected.facing) {
    info = check_facing(ctx, value);
  } else {
    info = expect_info(ctx, check_expr(ctx, *value), value, expected, what);
  }
  if (info.constant) sym.properties[prop.name.name] = *info.constant;
  check_range(ctx, info, value, spec.check, what);
  (void)decl;
}

// A mesh file is read relative to the script that declares it.
void check_mesh_file(CheckContext& ctx, const ast::Expr& e, const ConstValue& file) {
  const std::string& name = std::get<std::string>(file.value);
  const Module& module = ctx.program.modules[ctx.module];
  if (!ctx.options.allow_file_imports || module.stdlib) return;
  if (name.empty()) {
    ctx.diags.error("file-not-found", e.range, "the mesh file name is empty");
    return;
  }
  namespace fs = std::filesystem;
  const fs::path path = fs::path(name).is_absolute() ? fs::path(name) : fs::path(module.path).parent_path() / name;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    auto& diag = ctx.diags.error("file-not-found", e.range, "cannot find the mesh file " + quote_name(name));
    diag.notes.push_back({"looked for " + quote_name(path.lexically_normal().string()), {}});
  }
}
}  // namespace

// Range checks on constants. `what` names the value ("property 'radius'").
void check_range(CheckContext& ctx, const ExprInfo& info, const ast::Expr* e, Check check, const std::string& what) {
  if (e == nullptr || !info.constant || check == Check::none) return;
  const ConstValue& c = *info.constant;
  if (check == Check::positive_components) {
    if (!c.is_vector()) return;
    for (double v : c.vector()) {
      if (!(v > 0)) {
        ctx.diags.error("out-of-range", e->range, what + " must have positive components; found " + format_constant(c));
        return;
      }
    }
    return;
  }
  if (!c.is_number()) return;
  const double v = c.number();
  const std::string found = format_constant(c);
  switch (check) {
    case Check::positive:
      if (!(v > 0)) ctx.diags.error("out-of-range", e->range, what + " must be positive; found " + found);
      break;
    case Check::non_negative:
      if (!(v >= 0)) ctx.diags.error("out-of-range", e->range, what + " must not be negative; found " + found);
      break;
    case Check::poisson:
      if (!(v > kPoissonRatioLower && v < kPoissonRatioUpper))
        ctx.diags.error("out-of-range", e->range,
                        what + " (Poisson's ratio) must lie in (" + format_number(kPoissonRatioLower) + ", " +
                            format_number(kPoissonRatioUpper) + "); found " + found);
      break;
    case Check::friction:
      if (!(v >= 0 && v <= kMaxFriction))
        ctx.diags.error(
            "out-of-range", e->range,
            what + " (a Coulomb coefficient) must lie in [0, " + format_number(kMaxFriction) + "]; found " + found);
      break;
    case Check::element_count:
      if (!(v >= kMinCableElements && v <= kMaxCableElements) || v != std::floor(v))
        ctx.diags.error("out-of-range", e->range,
                        what + " must be an integer from " + std::to_string(kMinCableElements) + " to " +
                            std::to_string(kMaxCableElements) + "; found " + found);
      break;
    case Check::step_count:
      if (!(v >= kMinMoveSteps && v <= kMaxMoveSteps) || v != std::floor(v))
        ctx.diags.error("out-of-range", e->range,
                        what + " must be an integer from " + std::to_string(kMinMoveSteps) + " to " +
                            std::to_string(kMaxMoveSteps) + "; found " + found);
      break;
    default: break;
  }
}

namespace {
void check_manikin_model(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props) {
  (void)decl;
  auto it = props.find("sex");
  if (it == props.end() || it->second->values.empty()) return;
  auto c = sym.properties.find("sex");
  if (c != sym.properties.end() && c->second.is_string()) {
    const std::string& v = std::get<std::string>(c->second.value);
    if (v != "male" && v != "female")
      ctx.diags.error("out-of-range", it->second->values.front()->range,
                      "property 'sex' must be \"male\" or \"female\"; found \"" + v + "\"");
  }
}

void check_material(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props,
                    const std::string& title) {
  const ast::Property* iso = nullptr;
  const ast::Property* eff = nullptr;
  for (const auto& prop : decl.properties) {
    if (is_isotropic_property(prop.name.name) && iso == nullptr) iso = &prop;
    if (is_effective_property(prop.name.name) && eff == nullptr) eff = &prop;
  }
  MaterialForm base = sym.material_form;  // from `= base(...)`
  if (iso && eff) {
    auto& diag = ctx.diags.error("conflicting-properties", eff->name.range,
                                 title +
                                     " mixes the isotropic form (E, nu, density) and the effective form (EI, GJ, EA, "
                                     "linear_density); use one");
    diag.notes.push_back({"isotropic property " + quote_name(iso->name.name) + " given here", iso->name.range});
    sym.material_form = MaterialForm::unknown;
    return;
  }
  MaterialForm own = iso ? MaterialForm::isotropic : eff ? MaterialForm::effective : MaterialForm::unknown;
  if (own != MaterialForm::unknown && base != MaterialForm::unknown && own != base) {
    const ast::Property* p = iso ? iso : eff;
    ctx.diags.error("conflicting-properties", p->name.range,
                    title + " is based on a material of the " +
                        std::string(base == MaterialForm::isotropic ? "isotropic" : "effective") +
                        " form and cannot take " + quote_name(p->name.name));
    return;
  }
  sym.material_form = own != MaterialForm::unknown ? own : base;
  if (decl.init) return;  // overrides of a complete base
  if (own == MaterialForm::unknown) {
    missing_property(
        ctx, decl,
        title + " needs either E, nu and density (isotropic form) or EI, GJ, EA and linear_density (effective form)");
    return;
  }
  std::vector<std::string> missing;
  if (own == MaterialForm::isotropic) {
    for (const char* n : {"E", "nu", "density"})
      if (!props.count(n)) missing.push_back(n);
  } else {
    const bool ei = props.count("EI") > 0, ei1 = props.count("EI1") > 0, ei2 = props.count("EI2") > 0;
    if (ei && (ei1 || ei2)) {
      const ast::Property* p = props.at(ei1 ? "EI1" : "EI2");
      ctx.diags.error("conflicting-properties", p->name.range,
                      title + " gives both 'EI' and " + quote_name(p->name.name) + "; give 'EI', or 'EI1' and 'EI2'");
    } else if (!ei && !(ei1 && ei2)) {
      missing.push_back(ei1 ? "EI2" : ei2 ? "EI1" : "EI");
    }
    for (const char* n : {"GJ", "EA", "linear_density"})
      if (!props.count(n)) missing.push_back(n);
  }
  for (const auto& n : missing) missing_property(ctx, decl, title + " is missing the property " + quote_name(n));
}

void check_surface(CheckContext& ctx, const ast::Declaration& decl, const PropertyMap& props,
                   const std::string& title) {
  const bool on = props.count("on") > 0, point = props.count("point") > 0, normal = props.count("normal") > 0;
  if (on && (point || normal)) {
    const ast::Property* p = props.at(point ? "point" : "normal");
    ctx.diags.error("conflicting-properties", p->name.range,
                    title + " is given both 'on' a geometry and " + quote_name(p->name.name) + "; use one form");
  } else if (!on && !point && !normal) {
    missing_property(ctx, decl, title + " needs 'on GEOMETRY [face DIR]' or 'point P normal N'");
  } else if (!on && point != normal) {
    missing_property(ctx, decl, title + " is missing the property " + quote_name(point ? "normal" : "point"));
  }
  if (!on && props.count("face"))
    ctx.diags.error("conflicting-properties", props.at("face")->name.range, "'face' needs 'on GEOMETRY'");
}

using NestedDecls = std::vector<std::pair<const ast::Declaration*, Symbol*>>;

// A cable's length: given, or the sum of its segments (which must agree).
std::optional<double> check_cable_length(CheckContext& ctx, const ast::Declaration& decl, const Symbol& sym,
                                         const PropertyMap& props, const std::string& title,
                                         const NestedDecls& segments) {
  // Length: given, or the sum of the segments.
  std::optional<double> length;
  if (auto it = sym.properties.find("length"); it != sym.properties.end() && it->second.is_number())
    length = it->second.number();
  if (!segments.empty()) {
    double sum = 0;
    bool known = true;
    for (auto& [d, s] : segments) {
      auto it = s->properties.find("length");
      if (it == s->properties.end() || !it->second.is_number())
        known = false;
      else
        sum += it->second.number();
    }
    if (known) {
      if (length && !nearly_equal(*length, sum)) {
        ctx.diags.error(
            "segment-length-mismatch",
            props.at("length")->values.empty() ? decl.name.range : props.at("length")->values.front()->range,
            "the length of " + title + " (" + format_quantity({*length, Dimension::of_length()}) +
                ") differs from the sum of its segments (" + format_quantity({sum, Dimension::of_length()}) + ")");
      }
      if (!length) length = sum;
    }
  } else if (!props.count("length")) {
    missing_property(ctx, decl, title + " is missing the property 'length'");
  }
  return length;
}

// Material and section: on the cable, or per segment.
void check_cable_materials(CheckContext& ctx, const ast::Declaration& decl, const PropertyMap& props,
                           const std::string& title, const NestedDecls& segments) {
  const bool cable_material = props.count("material") > 0;
  const bool cable_section = props.count("section") > 0;
  auto form_of = [&](const ast::Property* prop) -> std::pair<MaterialForm, std::string> {
    if (prop == nullptr || prop->values.empty()) return {MaterialForm::unknown, ""};
    const ast::Expr* e = prop->values.front().get();
    const ExprInfo* info = ctx.program.info(*e);
    if (auto it = ctx.call_forms.find(e); it != ctx.call_forms.end()) {
      const ast::Call* c = e->as<ast::Call>();
      return {it->second, c ? std::string(c->callee_name()) : std::string()};
    }
    if (info && info->symbol) return {material_form_of(ctx, info->symbol), info->symbol->name};
    return {MaterialForm::unknown, ""};
  };
  if (segments.empty()) {
    if (!cable_material) missing_property(ctx, decl, title + " is missing the property 'material'");
    auto [form, name] = form_of(cable_material ? props.at("material") : nullptr);
    if (form == MaterialForm::isotropic && !cable_section)
      missing_property(
          ctx, decl, title + " needs a 'section': its material " + quote_name(name) + " is given by E, nu and density");
  } else if (!decl.incomplete) {  // else the cable's own material or section line may be what was lost
    for (auto& [d, s] : segments) {
      auto sp = collect_properties_quiet(*d);
      const ast::Property* mat =
          sp.count("material") ? sp.at("material") : (cable_material ? props.at("material") : nullptr);
      if (mat == nullptr) {
        missing_property(ctx, *d,
                         decl_title(*d) + " is missing the property 'material' (and " + title + " gives none)");
        continue;
      }
      auto [form, name] = form_of(mat);
      if (form == MaterialForm::isotropic && !sp.count("section") && !cable_section)
        missing_property(
            ctx, *d,
            decl_title(*d) + " needs a 'section': its material " + quote_name(name) + " is given by E, nu and density");
    }
  }
}

// The clips: one type each, within the cable's length, not two locked at one arc length.
void check_cable_clips(CheckContext& ctx, const std::string& title, const NestedDecls& clips,
                       std::optional<double> length) {
  struct Locked {
    double at;
    const ast::Declaration* decl;
  };
  std::vector<Locked> locked;
  for (auto& [d, s] : clips) {
    check_declaration(ctx, *d, *s);
    auto cp = collect_properties_quiet(*d);
    const char* types[] = {"fixed", "ball", "ring"};
    const ast::Property* first_type = nullptr;
    for (const auto& prop : d->properties) {
      for (const char* t : types) {
        if (prop.name.name != t) continue;
        if (first_type == nullptr) {
          first_type = &prop;
        } else if (first_type->name.name != prop.name.name) {
          auto& diag = ctx.diags.error("conflicting-properties", prop.name.range,
                                       decl_title(*d) + " has two types, " + quote_name(first_type->name.name) +
                                           " and " + quote_name(prop.name.name) + "; give one of fixed, ball, ring");
          diag.notes.push_back({"first type given here", first_type->name.range});
        }
      }
    }
    auto at = s->properties.find("at");
    if (at == s->properties.end() || !at->second.is_number() || !cp.count("at") || cp.at("at")->values.empty())
      continue;
    const double a = at->second.number();
    const ast::Expr* at_expr = cp.at("at")->values.front().get();
    if (length && (a < 0 || a > *length + 1e-12 * std::max(1.0, *length))) {
      auto& diag = ctx.diags.error(
          "out-of-range", at_expr->range,
          "arc length " + format_quantity({a, Dimension::of_length()}) + " of " + decl_title(*d) +
              " lies outside [0, " + format_quantity({*length, Dimension::of_length()}) + "], the length of " + title);
      (void)diag;
    } else if (!length && a < 0) {
      ctx.diags.error("out-of-range", at_expr->range,
                      "arc length " + format_quantity({a, Dimension::of_length()}) + " of " + decl_title(*d) +
                          " must not be negative");
    }
    if (!cp.count("sliding")) {
      for (const auto& other : locked) {
        if (nearly_equal(other.at, a)) {
          auto& diag =
              ctx.diags.error("duplicate-clip-position", at_expr->range,
                              decl_title(*d) + " and " + decl_title(*other.decl) + " are both locked at arc length " +
                                  format_quantity({a, Dimension::of_length()}));
          diag.notes.push_back({decl_title(*other.decl) + " is declared here", other.decl->name.range});
          break;
        }
      }
      locked.push_back({a, d});
    }
  }
}

void check_cable(CheckContext& ctx, const ast::Declaration& decl, Symbol& sym, const PropertyMap& props,
                 const std::string& title) {
  NestedDecls segments, clips;
  for (const auto& nested : decl.nested) {
    Symbol* ns = const_cast<Symbol*>(ctx.program.symbol_of(nested.get()));
    if (ns == nullptr) continue;
    if (nested->decl_kind == DeclKind::segment) segments.push_back({nested.get(), ns});
    if (nested->decl_kind == DeclKind::clip) clips.push_back({nested.get(), ns});
  }
  for (auto& [d, s] : segments) check_declaration(ctx, *d, *s);

  const std::optional<double> length = check_cable_length(ctx, decl, sym, props, title, segments);
  sym.cable_length = length;
  check_cable_materials(ctx, decl, props, title, segments);
  check_cable_clips(ctx, title, clips, length);
}

PropertyMap collect_properties_quiet(const ast::Declaration& decl) {
  PropertyMap props;
  for (const auto& prop : decl.properties) props.emplace(prop.name.name, &prop);
  return props;
}

void check_clip_group(CheckContext& ctx, const ast::Declaration& decl, const PropertyMap& props,
                      const std::string& title) {
  auto it = props.find("clips");
  if (it == props.end() || it->second->values.empty()) {
    ctx.diags.error("empty-clip-group", decl.name.range,
                    title + " has no clips; give them with 'clips cable.clip, ...'");
  } else {
    std::map<const Symbol*, const ast::Expr*> seen;
    for (const auto& v : it->second->values) {
      ExprInfo info =
          expect_info(ctx, check_expr(ctx, *v), v.get(), Expected::kind(TypeKind::clip), "property 'clips'");
      if (info.symbol && info.type.kind == TypeKind::clip) {
        auto [pos, inserted] = seen.emplace(info.symbol, v.get());
        if (!inserted) {
          auto& diag = ctx.diags.error("duplicate-argument", v->range,
                                       "clip " + quote_name(info.symbol->name) + " is listed twice");
          diag.notes.push_back({"first listed here", pos->second->range});
        }
        auto grouped = ctx.grouped_clips.emplace(info.symbol, &decl);
        if (!grouped.second && grouped.first->second != &decl) {
          auto& diag = ctx.diags.error(
              "conflicting-properties", v->range,
              "clip " + quote_name(info.symbol->name) + " already belongs to " + decl_title(*grouped.first->second));
          diag.notes.push_back({"that clip group is declared here", grouped.first->second->name.range});
        }
      }
    }
  }
  if (props.count("free")) {
    for (const char* n : {"pose", "dir", "up"}) {
      if (props.count(n)) {
        ctx.diags.error("conflicting-properties", props.at(n)->name.range,
                        title + " is 'free' (solved for) and cannot also have a prescribed " + quote_name(n));
        break;
      }
    }
  }
}
}  // namespace

MaterialForm material_form_of(CheckContext& ctx, const Symbol* s, int depth) {
  if (s == nullptr || depth > 32) return MaterialForm::unknown;
  if (s->material_form != MaterialForm::unknown) return s->material_form;
  if (s->decl == nullptr || s->decl->decl_kind != DeclKind::material) return MaterialForm::unknown;
  // Not checked yet (declared later): read the form from its properties.
  bool iso = false, eff = false;
  for (const auto& prop : s->decl->properties) {
    iso = iso || is_isotropic_property(prop.name.name);
    eff = eff || is_effective_property(prop.name.name);
  }
  if (iso != eff) return iso ? MaterialForm::isotropic : MaterialForm::effective;
  if (iso && eff) return MaterialForm::unknown;
  if (s->decl->init) {
    const ast::Expr* e = s->decl->init.get();
    if (const auto* c = e->as<ast::Call>()) e = c->callee.get();
    if (const auto* n = e ? e->as<ast::Name>() : nullptr) {
      const Scope* scope = s->module < ctx.module_scopes.size() ? ctx.module_scopes[s->module] : nullptr;
      if (scope) return material_form_of(ctx, scope->find(n->id.name), depth + 1);
    }
  }
  return MaterialForm::unknown;
}

}  // namespace marionette::lang::check
