#include "lang/ast_printer.hpp"

#include <type_traits>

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

  void quoted(const std::string& s) { out += string_literal_text(s); }

  void opt(const char* label, const ExprPtr& e) {
    if (!e) return;
    out += std::string(" (") + label + " ";
    expr(*e);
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
    visit(s, [&](const auto& n) { node(n); });
  }

  void node(const Import& i) {
    out += "(import ";
    quoted(i.path);
    out += ')';
  }

  void node(const Declaration& d) { declaration(d); }

  void node(const Task& t) {
    out += "(task " + t.name.name + " ";
    block(t.body);
    out += ')';
  }

  void node(const Proc& p) {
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
  }

  void node(const Let& l) {
    out += "(let " + l.name.name + " ";
    if (l.value) {
      expr(*l.value);
    } else {
      out += "<error>";  // its expression failed to parse
    }
    out += ')';
  }

  void node(const Assign& a) {
    out += "(assign " + a.target.name + " ";
    expr(*a.value);
    out += ')';
  }

  void node(const For& f) {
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
  }

  void node(const If& i) {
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
  }

  void node(const Print& p) {
    out += "(print";
    for (const auto& v : p.values) {
      out += ' ';
      expr(*v);
    }
    out += ')';
  }

  void node(const Expect& e) {
    out += e.is_approx() ? "(expect~ " : "(expect ";
    expr(*e.value);
    if (e.is_approx()) {
      out += ' ';
      expr(*e.expected);
      out += ' ';
      expr(*e.tolerance);
    }
    out += ')';
  }

  void node(const CallStmt& c) { expr(*c.call); }

  // An instruction, from its parts (ast.hpp's Instruction): "(name part part ...)".
  template <class T>
  requires std::is_base_of_v<Instruction, T>
  void node(const T& instruction) {
    Printer body;
    Parts parts{stmt_kind_name(T::static_kind), body};
    instruction.parts(parts);
    out += std::string("(") + parts.head + body.out + ")";
  }

  // What an instruction's parts() writes to: its head, and its parts into `body`.
  struct Parts {
    const char* head;
    Printer& body;
    Parts& name(const char* n) {
      head = n;
      return *this;
    }
    Parts& operand(const ExprPtr& e) {
      body.out += ' ';
      body.expr(*e);
      return *this;
    }
    Parts& option(const char* label, const ExprPtr& e) {
      body.opt(label, e);
      return *this;
    }
    Parts& option(const char* label, const ExprPtr& a, const ExprPtr& b) {
      if (!a) return *this;
      body.out += std::string(" (") + label + " ";
      body.expr(*a);
      body.out += ' ';
      body.expr(*b);
      body.out += ')';
      return *this;
    }
    Parts& option(const char* label, const std::vector<ExprPtr>& list) {
      if (list.empty()) return *this;
      body.out += std::string(" (") + label;
      for (const ExprPtr& e : list) {
        body.out += ' ';
        body.expr(*e);
      }
      body.out += ')';
      return *this;
    }
    Parts& word(const char* w) {
      body.out.append(" ").append(w);
      return *this;
    }
  };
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
