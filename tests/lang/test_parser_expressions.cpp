// Parser: expressions (precedence, calls, axis literals, units) to their trees, and the exact source
// ranges of every node; helpers in parser_test_util.hpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "lang/ast.hpp"
#include "lang/ast_printer.hpp"
#include "lang/diagnostics.hpp"
#include "lang/parser.hpp"
#include "lang/source.hpp"
#include "lang/syntax_schema.hpp"
#include "tests/lang/parser_test_util.hpp"

namespace marionette::lang {
namespace {

using namespace parser_testing;
using ::testing::ElementsAre;

// ---------------------------------------------------------------------------------------------
// Expressions

TEST(Parser, Literals) {
  EXPECT_EQ(ex("12"), "(num 12)");
  EXPECT_EQ(ex("\"a\\\"b\""), "\"a\\\"b\"");
  EXPECT_EQ(ex("true"), "true");
  EXPECT_EQ(ex("false"), "false");
  EXPECT_EQ(ex("(1, 2, 3)"), "(vec (num 1) (num 2) (num 3))");
  EXPECT_EQ(ex("(a, b, 1 m)"), "(vec a b (num 1 m))");
  EXPECT_EQ(ex("(x)"), "(group x)");
  EXPECT_EQ(ex("[1, 2]"), "(list (num 1) (num 2))");
}

TEST(Parser, PrecedenceAndAssociativity) {
  EXPECT_EQ(ex("a or b and c"), "(or a (and b c))");
  EXPECT_EQ(ex("a and b or c"), "(or (and a b) c)");
  EXPECT_EQ(ex("not a and b"), "(and (not a) b)");
  EXPECT_EQ(ex("not a == b"), "(not (== a b))");
  EXPECT_EQ(ex("not not a"), "(not (not a))");
  EXPECT_EQ(ex("a < b + c"), "(< a (+ b c))");
  EXPECT_EQ(ex("a + b * c"), "(+ a (* b c))");
  EXPECT_EQ(ex("a - b - c"), "(- (- a b) c)");
  EXPECT_EQ(ex("a / b * c"), "(* (/ a b) c)");
  EXPECT_EQ(ex("-a * b"), "(* (- a) b)");
  EXPECT_EQ(ex("-a ^ 2"), "(- (^ a (num 2)))");
  EXPECT_EQ(ex("a ^ b ^ c"), "(^ a (^ b c))");
  EXPECT_EQ(ex("2 ^ -1"), "(^ (num 2) (- (num 1)))");
  EXPECT_EQ(ex("a ^ 2 * b"), "(* (^ a (num 2)) b)");
  EXPECT_EQ(ex("- - a"), "(- (- a))");
  EXPECT_EQ(ex("+a"), "(+ a)");
  EXPECT_EQ(ex("a == b or c != d"), "(or (== a b) (!= c d))");
  EXPECT_EQ(ex("a <= b and c >= d and e > f"), "(and (and (<= a b) (>= c d)) (> e f))");
  EXPECT_EQ(ex("f(x).y[2]"), "([] (. (call f x) y) (num 2))");
  EXPECT_EQ(ex("-f(x)[0]"), "(- ([] (call f x) (num 0)))");
  EXPECT_EQ(ex("a.b.c"), "(. (. a b) c)");
  EXPECT_EQ(ex("(a + b) * c"), "(* (group (+ a b)) c)");
}

TEST(Parser, InConversionBindsLoosest) {
  EXPECT_EQ(ex("a + b in mm"), "(in (+ a b) mm)");
  EXPECT_EQ(ex("a < b or c in N"), "(in (or (< a b) c) N)");
  EXPECT_EQ(ex("norm(force(hose.handle)) in N"), "(in (call norm (call force (. hose handle))) N)");
  EXPECT_EQ(ex("x in kg/m^3"), "(in x kg/m^3)");
  EXPECT_EQ(ex("f(x in mm, y)"), "(call f (in x mm) y)");
}

TEST(Parser, CallsWithNamedArguments) {
  EXPECT_EQ(ex("hollow_circle(outer: 24 mm, inner: 16 mm)"),
            "(call hollow_circle (outer: (num 24 mm)) (inner: (num 16 mm)))");
  EXPECT_EQ(ex("min(a, b, c)"), "(call min a b c)");
  EXPECT_EQ(ex("f()"), "(call f)");
  EXPECT_EQ(ex("f(a,\n  b,\n)"), "(call f a b)");
  EXPECT_EQ(ex("family(sex: \"female\", stature: 1.62 m, mass: 60 kg)"),
            "(call family (sex: \"female\") (stature: (num 1.62 m)) (mass: (num 60 kg)))");
  EXPECT_EQ(ex("force(c) + torque(c)"), "(+ (call force c) (call torque c))");
  SourceManager sources;
  const auto id = sources.add("e", "f(a, name: b)");
  DiagnosticEngine d(sources);
  auto e = parse_expression(sources.file(id), d);
  const auto* call = e->as<ast::Call>();
  ASSERT_NE(call, nullptr);
  EXPECT_EQ(call->callee_name(), "f");
  ASSERT_EQ(call->args.size(), 2u);
  EXPECT_FALSE(call->args[0].name.has_value());
  ASSERT_TRUE(call->args[1].name.has_value());
  EXPECT_EQ(call->args[1].name->name, "name");
  EXPECT_EQ(call->args[1].name->range.begin, 5u);
  EXPECT_EQ(call->args[1].name->range.end, 9u);
  EXPECT_EQ(call->args[1].range.begin, 5u);
  EXPECT_EQ(call->args[1].range.end, 12u);
  EXPECT_EQ(call->open_paren.begin, 1u);
}

TEST(Parser, AxisLiteralsOnlyInDirectionContexts) {
  EXPECT_EQ(ex("-x"), "(- x)");
  EXPECT_EQ(ex("frame(dir: -x, up: +z, at: -y)"), "(call frame (dir: -x) (up: +z) (at: (- y)))");
  EXPECT_EQ(sx("fixture f at (0, 0, 0) m dir -x up + y"),
            "(decl fixture f (at (vec (num 0) (num 0) (num 0) m)) (dir -x) (up +y))");
  EXPECT_EQ(sx("fixture f at p dir d"), "(decl fixture f (at p) (dir d))");
  EXPECT_EQ(sx("let x = 1\nlet y = -x"), "(let x (num 1))\n(let y (- x))");
  EXPECT_EQ(in_task("grasp a.b with right_hand free about -y"), "(grasp (. a b) right_hand (free-about -y))");
  EXPECT_EQ(in_task("grasp a.b with right_hand offset -x"), "(grasp (. a b) right_hand (offset (- x)))");
}

TEST(Parser, UnitExpressions) {
  EXPECT_EQ(ex("1100 kg/m^3"), "(num 1100 kg/m^3)");
  EXPECT_EQ(ex("0.015 N*m^2"), "(num 0.015 N*m^2)");
  EXPECT_EQ(ex("(0, 1.5, 0) 1/m"), "(vec (num 0) (num 1.5) (num 0) 1/m)");
  EXPECT_EQ(ex("10 deg/m"), "(num 10 deg/m)");
  EXPECT_EQ(ex("5 N/mm"), "(num 5 N/mm)");
  EXPECT_EQ(ex("3 m^-1"), "(num 3 m^-1)");
  EXPECT_EQ(ex("5%"), "(num 5 %)");
  EXPECT_EQ(ex("12mm"), "(num 12 mm)");
  EXPECT_EQ(ex("2 N*m"), "(num 2 N*m)");
  EXPECT_EQ(ex("1 kN"), "(num 1 kN)");
  EXPECT_EQ(ex("8 GPa + 1 kPa + 2 Pa"), "(+ (+ (num 8 GPa) (num 1 kPa)) (num 2 Pa))");
  EXPECT_EQ(ex("1 J + 2 rad + 3 ms + 4 km + 5 g"),
            "(+ (+ (+ (+ (num 1 J) (num 2 rad)) (num 3 ms)) (num 4 km)) (num 5 g))");
  // After a number a unit name is always a unit; parentheses make a variable of it.
  EXPECT_EQ(ex("2 m / s"), "(num 2 m/s)");
  EXPECT_EQ(ex("2 m / (s)"), "(/ (num 2 m) (group s))");
  EXPECT_EQ(ex("2 m * x"), "(* (num 2 m) x)");
  EXPECT_EQ(ex("2 * m"), "(* (num 2) m)");
  EXPECT_EQ(ex("2 m ^ k"), "(^ (num 2 m) k)");
  EXPECT_EQ(ex("2 ^ 3"), "(^ (num 2) (num 3))");
}

TEST(ParserErrors, UnitAfterAGroupIsAnError) {
  EXPECT_THAT(
      errs("let x = (2) m"),
      ElementsAre("1:13 syntax: unexpected unit 'm': a unit must follow a number or a vector literal directly"));
}

TEST(Parser, UnitFactorsAsWritten) {
  SourceManager sources;
  const auto id = sources.add("e", "1100 kg*m/s^2/m^-3");
  DiagnosticEngine d(sources);
  auto e = parse_expression(sources.file(id), d);
  ASSERT_FALSE(d.has_errors());
  const auto* n = e->as<ast::NumberLiteral>();
  ASSERT_NE(n, nullptr);
  EXPECT_EQ(n->value, 1100);
  EXPECT_EQ(n->text, "1100");
  ASSERT_TRUE(n->unit.has_value());
  const auto& f = n->unit->factors;
  ASSERT_EQ(f.size(), 4u);
  EXPECT_EQ(f[0].name, "kg");
  EXPECT_FALSE(f[0].divides);
  EXPECT_EQ(f[0].power(), 1);
  EXPECT_EQ(f[1].name, "m");
  EXPECT_EQ(f[2].name, "s");
  EXPECT_TRUE(f[2].divides);
  EXPECT_TRUE(f[2].has_exponent);
  EXPECT_EQ(f[2].exponent, 2);
  EXPECT_EQ(f[2].power(), -2);
  EXPECT_EQ(f[3].exponent, -3);
  EXPECT_EQ(f[3].power(), 3);
  EXPECT_EQ(f[2].range.begin, 10u);
  EXPECT_EQ(f[2].range.end, 13u);
  EXPECT_EQ(n->unit->range.begin, 5u);
  EXPECT_EQ(n->unit->range.end, 18u);
  EXPECT_EQ(n->number_range.end, 4u);
  EXPECT_EQ(n->range.end, 18u);
  EXPECT_EQ(ast::unit_text(*n->unit), "kg*m/s^2/m^-3");
}

TEST(Parser, ReciprocalUnit) {
  SourceManager sources;
  const auto id = sources.add("e", "(0, 1.5, 0) 1/m");
  DiagnosticEngine d(sources);
  auto e = parse_expression(sources.file(id), d);
  const auto* v = e->as<ast::VectorLiteral>();
  ASSERT_TRUE(v && v->unit);
  ASSERT_EQ(v->unit->factors.size(), 2u);
  EXPECT_TRUE(v->unit->factors[0].is_one());
  EXPECT_EQ(v->unit->factors[1].power(), -1);
  EXPECT_EQ(v->range.begin, 0u);
  EXPECT_EQ(v->range.end, 15u);
}

TEST(Parser, UnitNamesAreTheLanguageUnits) {
  for (const char* u : {"mm", "cm", "m", "km", "g", "kg", "s", "ms", "min", "N", "kN", "Pa", "kPa", "MPa", "GPa", "J",
                        "rad", "deg", "%"}) {
    EXPECT_TRUE(is_unit_name(u)) << u;
  }
  EXPECT_FALSE(is_unit_name("inch"));
  EXPECT_FALSE(is_unit_name("M"));
}

// ---------------------------------------------------------------------------------------------
// Source ranges

TEST(Parser, RangesCoverExactlyTheConstruct) {
  const std::string text = "manikin op = male50 at (0, -0.55, 0) m facing +y\n";
  auto p = parse_text(text);
  ASSERT_TRUE(p->errors().empty());
  const auto* d = p->script->statements[0]->as<ast::Declaration>();
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(p->text(d->range), "manikin op = male50 at (0, -0.55, 0) m facing +y");
  EXPECT_EQ(p->text(d->kind_range), "manikin");
  EXPECT_EQ(p->text(d->name.range), "op");
  EXPECT_EQ(p->text(d->init->range), "male50");
  EXPECT_EQ(p->text(d->properties[0].range), "at (0, -0.55, 0) m");
  EXPECT_EQ(p->text(d->properties[0].name.range), "at");
  EXPECT_EQ(p->text(d->properties[0].values[0]->range), "(0, -0.55, 0) m");
  const auto* v = d->properties[0].values[0]->as<ast::VectorLiteral>();
  EXPECT_EQ(p->text(v->components[1]->range), "-0.55");
  EXPECT_EQ(p->text(v->unit->range), "m");
  EXPECT_EQ(p->text(d->properties[1].values[0]->range), "+y");
  EXPECT_EQ(d->range.file, p->id);
}

TEST(Parser, RangesOfStatementsAndBlocks) {
  const std::string text = "task t {\n  grasp hose.handle with right_hand   # c\n  if a { wait 1 s }\n}\n";
  auto p = parse_text(text);
  ASSERT_TRUE(p->errors().empty());
  const auto* t = p->script->statements[0]->as<ast::Task>();
  EXPECT_EQ(p->text(t->range), "task t {\n  grasp hose.handle with right_hand   # c\n  if a { wait 1 s }\n}");
  EXPECT_EQ(p->text(t->body.range).front(), '{');
  EXPECT_EQ(p->text(t->body.range).back(), '}');
  const auto* g = t->body.statements[0]->as<ast::Grasp>();
  EXPECT_EQ(p->text(g->range), "grasp hose.handle with right_hand");
  const auto* m = g->clip->as<ast::Member>();
  EXPECT_EQ(p->text(m->object->range), "hose");
  EXPECT_EQ(p->text(m->member.range), "handle");
  const auto* i = t->body.statements[1]->as<ast::If>();
  EXPECT_EQ(p->text(i->range), "if a { wait 1 s }");
  EXPECT_EQ(p->text(i->branches[0].body.range), "{ wait 1 s }");
  ASSERT_EQ(p->script->comments.size(), 1u);
  EXPECT_EQ(p->script->comments[0].text, "# c");
}

TEST(Parser, RangesOfOperators) {
  SourceManager sources;
  const auto id = sources.add("e", "a  +  b * -c in mm");
  DiagnosticEngine d(sources);
  auto e = parse_expression(sources.file(id), d);
  const auto* c = e->as<ast::Convert>();
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->range.begin, 0u);
  EXPECT_EQ(c->range.end, 18u);
  EXPECT_EQ(c->unit.range.begin, 16u);
  const auto* add = c->value->as<ast::Binary>();
  ASSERT_NE(add, nullptr);
  EXPECT_EQ(add->op_range.begin, 3u);
  EXPECT_EQ(add->range.end, 12u);
  const auto* mul = add->rhs->as<ast::Binary>();
  const auto* neg = mul->rhs->as<ast::Unary>();
  ASSERT_NE(neg, nullptr);
  EXPECT_EQ(neg->op_range.begin, 10u);
  EXPECT_EQ(neg->range.begin, 10u);
  EXPECT_EQ(neg->range.end, 12u);
}

TEST(Parser, VisitWalksEveryNode) {
  auto p = parse_text("let v = f(1 m, [a.b, c[0]], (x, y, z) mm, -(p in m), +x) ^ 2 and not q");
  ASSERT_TRUE(p->errors().empty());
  int names = 0, numbers = 0, nodes = 0;
  std::function<void(const ast::Expr&)> walk = [&](const ast::Expr& e) {
    ++nodes;
    ast::visit(e, ast::overloaded{
                      [&](const ast::Name&) { ++names; },
                      [&](const ast::NumberLiteral&) { ++numbers; },
                      [&](const ast::Call& c) {
                        walk(*c.callee);
                        for (const auto& a : c.args) walk(*a.value);
                      },
                      [&](const ast::ListLiteral& l) {
                        for (const auto& x : l.elements) walk(*x);
                      },
                      [&](const ast::VectorLiteral& v) {
                        for (const auto& x : v.components) walk(*x);
                      },
                      [&](const ast::Member& m) { walk(*m.object); },
                      [&](const ast::Index& i) {
                        walk(*i.object);
                        walk(*i.index);
                      },
                      [&](const ast::Unary& u) { walk(*u.operand); },
                      [&](const ast::Binary& b) {
                        walk(*b.lhs);
                        walk(*b.rhs);
                      },
                      [&](const ast::Group& g) { walk(*g.inner); },
                      [&](const ast::Convert& c) { walk(*c.value); },
                      [&](const auto&) {},
                  });
  };
  walk(*p->script->statements[0]->as<ast::Let>()->value);
  EXPECT_EQ(names, 9);  // f a c x y z p x q
  EXPECT_EQ(numbers, 3);
  EXPECT_EQ(nodes, 24);
}

}  // namespace
}  // namespace marionette::lang
