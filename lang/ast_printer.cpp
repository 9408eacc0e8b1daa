#include "lang/ast_printer.hpp"

namespace marionette::lang {

namespace {

using namespace ast;

class Printer {
 public:
  std::string out;

  void expr(const Expr& e) {
    visit(e, overloaded{
                 [&](const NumberLiteral& n) {
                   out += "(num " + n.text;
                   if (n.unit) out.append(" ").append(unit_text(*n.unit));
                   out += ')';
                 },
                 [&](const StringLiteral& s) { quoted(s.value); },
                 [&](const BoolLiteral& b) { out += b.value ? "true" : "false"; },
                 [&](const Name& n) { out += n.id.name; },
                 [&](const AxisLiteral& a) {
                   out += a.sign < 0 ? '-' : '+';
                   out += a.axis;
                 },
                 [&](const VectorLiteral& v) {
                   out += "(vec";
                   for (const auto& c : v.components) {
                     out += ' ';
                     expr(*c);
                   }
                   if (v.unit) out.append(" ").append(unit_text(*v.unit));
                   out += ')';
                 },
                 [&](const ListLiteral& l) {
                   out += "(list";
                   for (const auto& c : l.elements) {
                     out += ' ';
                     expr(*c);
                   }
                   out += ')';
                 },
                 [&](const Group& g) {
                   out += "(group ";
                   expr(*g.inner);
                   out += ')';
                 },
                 [&](const Call& c) {
                   out += "(call ";
                   expr(*c.callee);
                   for (const auto& a : c.args) {
                     out += ' ';
                     if (a.name) {
                       out += "(" + a.name->name + ": ";
                       expr(*a.value);
                       out += ')';
                     } else {
                       expr(*a.value);
                     }
                   }
                   out += ')';
                 },
                 [&](const Member& m) {
                   out += "(. ";
                   expr(*m.object);
                   out += " " + m.member.name + ")";
                 },
                 [&](const Index& i) {
                   out += "([] ";
                   expr(*i.object);
                   out += ' ';
                   expr(*i.index);
                   out += ')';
                 },
                 [&](const Unary& u) {
                   out += std::string("(") + unary_op_text(u.op) + " ";
                   expr(*u.operand);
                   out += ')';
                 },
                 [&](const Binary& b) {
                   out += std::string("(") + binary_op_text(b.op) + " ";
                   expr(*b.lhs);
                   out += ' ';
                   expr(*b.rhs);
                   out += ')';
                 },
                 [&](const Convert& c) {
                   out += "(in ";
                   expr(*c.value);
                   out.append(" ").append(unit_text(c.unit)).append(")");
                 },
             });
  }

  void quoted(const std::string& s) {
    out += '"';
    for (char c : s) {
      switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\t': out += "\\t"; break;
        default: out += c;
      }
    }
    out += '"';
  }

  void opt(const char* label, const ExprPtr& e) {
    if (!e) return;
    out += std::string(" (") + label + " ";
    expr(*e);
    out += ')';
  }

  // `via P, Q`: (via P Q), nothing when there are none.
  void via(const std::vector<ExprPtr>& points) {
    if (points.empty()) return;
    out += " (via";
    for (const ExprPtr& p : points) {
      out += ' ';
      expr(*p);
    }
    out += ')';
  }

  void block(const Block& b) {
    out += "(block";
    for (const auto& s : b.statements) {
      out += ' ';
      stmt(*s);
    }
    out += ')';
  }

  void property(const Property& p) {
    out += "(" + p.name.name;
    for (const auto& v : p.values) {
      out += ' ';
      expr(*v);
    }
    out += ')';
  }

  void declaration(const Declaration& d) {
    out += std::string("(decl ") + decl_kind_name(d.decl_kind) + " " + d.name.name;
    if (d.init) {
      out += " (= ";
      expr(*d.init);
      out += ')';
    }
    for (const auto& p : d.properties) {
      if (p.in_block) continue;
      out += ' ';
      property(p);
    }
    if (d.block) {
      out += " (block";
      // Block properties and nested declarations in source order.
      std::size_t pi = 0, ni = 0;
      std::vector<const Property*> inner;
      for (const auto& p : d.properties) {
        if (p.in_block) inner.push_back(&p);
      }
      while (pi < inner.size() || ni < d.nested.size()) {
        const bool take_property =
            ni >= d.nested.size() || (pi < inner.size() && inner[pi]->range.begin < d.nested[ni]->range.begin);
        out += ' ';
        if (take_property) {
          property(*inner[pi++]);
        } else {
          declaration(*d.nested[ni++]);
        }
      }
      out += ')';
    }
    out += ')';
  }

  void stmt(const Stmt& s) {
    visit(s, overloaded{
                 [&](const Import& i) {
                   out += "(import ";
                   quoted(i.path);
                   out += ')';
                 },
                 [&](const Declaration& d) { declaration(d); },
                 [&](const Task& t) {
                   out += "(task " + t.name.name + " ";
                   block(t.body);
                   out += ')';
                 },
                 [&](const Proc& p) {
                   out += "(proc " + p.name.name + " (params";
                   for (const auto& param : p.params) {
                     out += ' ';
                     if (param.default_value) {
                       out += "(" + param.name.name + " ";
                       expr(*param.default_value);
                       out += ')';
                     } else {
                       out += param.name.name;
                     }
                   }
                   out += ") ";
                   block(p.body);
                   out += ')';
                 },
                 [&](const Let& l) {
                   out += "(let " + l.name.name + " ";
                   if (l.value) {
                     expr(*l.value);
                   } else {
                     out += "<error>";  // its expression failed to parse
                   }
                   out += ')';
                 },
                 [&](const Assign& a) {
                   out += "(assign " + a.target.name + " ";
                   expr(*a.value);
                   out += ')';
                 },
                 [&](const For& f) {
                   out += "(for " + f.variable.name + " ";
                   if (f.is_range()) {
                     out += "(.. ";
                     expr(*f.source);
                     out += ' ';
                     expr(*f.range_end);
                     opt("step", f.step);
                     out += ')';
                   } else {
                     expr(*f.source);
                   }
                   out += ' ';
                   block(f.body);
                   out += ')';
                 },
                 [&](const If& i) {
                   out += "(if";
                   for (const auto& b : i.branches) {
                     out += " (branch ";
                     expr(*b.condition);
                     out += ' ';
                     block(b.body);
                     out += ')';
                   }
                   if (i.else_block) {
                     out += " (else ";
                     block(*i.else_block);
                     out += ')';
                   }
                   out += ')';
                 },
                 [&](const Print& p) {
                   out += "(print";
                   for (const auto& v : p.values) {
                     out += ' ';
                     expr(*v);
                   }
                   out += ')';
                 },
                 [&](const Expect& e) {
                   out += e.is_approx() ? "(expect~ " : "(expect ";
                   expr(*e.value);
                   if (e.is_approx()) {
                     out += ' ';
                     expr(*e.expected);
                     out += ' ';
                     expr(*e.tolerance);
                   }
                   out += ')';
                 },
                 [&](const CallStmt& c) { expr(*c.call); },
                 [&](const Grasp& g) {
                   out += "(grasp ";
                   expr(*g.clip);
                   out += ' ';
                   expr(*g.hand);
                   opt("offset", g.offset);
                   opt("free-about", g.free_about);
                   via(g.via);
                   out += ')';
                 },
                 [&](const Release& r) {
                   out += "(release ";
                   expr(*r.hand);
                   out += ')';
                 },
                 [&](const Move& m) {
                   out += m.mode == MoveMode::along ? "(move-along " : "(move-to ";
                   expr(*m.clip);
                   out += ' ';
                   expr(*m.target);
                   if (m.tolerance_from) {
                     out += " (tolerance ";
                     expr(*m.tolerance_from);
                     out += ' ';
                     expr(*m.tolerance_to);
                     out += ')';
                   }
                   opt("steps", m.steps);
                   via(m.via);
                   out += ')';
                 },
                 [&](const Support& s) {
                   out += "(support ";
                   expr(*s.hand);
                   out += ' ';
                   expr(*s.surface);
                   opt("at", s.at);
                   out += ')';
                 },
                 [&](const Snap& s) {
                   out += "(snap ";
                   expr(*s.clip);
                   out += ' ';
                   expr(*s.fixture);
                   opt("force", s.force);
                   opt("over", s.over);
                   out += ')';
                 },
                 [&](const Look& l) {
                   out += "(look ";
                   expr(*l.target);
                   out += ')';
                 },
                 [&](const Wait& w) {
                   out += "(wait ";
                   expr(*w.duration);
                   out += ')';
                 },
                 [&](const Feedback& f) { out += f.on ? "(feedback on)" : "(feedback off)"; },
                 [&](const Feet& f) { out += f.mode == FeetMode::fixed ? "(feet fixed)" : "(feet sliding)"; },
                 [&](const Reset&) { out += "(reset)"; },
             });
  }
};

}  // namespace

std::string to_sexpr(const ast::Expr& expr) {
  Printer p;
  p.expr(expr);
  return p.out;
}

std::string to_sexpr(const ast::Stmt& stmt) {
  Printer p;
  p.stmt(stmt);
  return p.out;
}

std::string to_sexpr(const ast::Script& script) {
  Printer p;
  for (const auto& s : script.statements) {
    p.stmt(*s);
    p.out += '\n';
  }
  return p.out;
}

bool structurally_equal(const ast::Script& a, const ast::Script& b) { return to_sexpr(a) == to_sexpr(b); }

}  // namespace marionette::lang
