// Parser: every construct of docs/language.md to its tree (as S-expressions), precedence, units,
// axis literals, exact source ranges, error messages with exact positions, recovery, limits.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "lang/ast.hpp"
#include "lang/ast_printer.hpp"
#include "lang/diagnostics.hpp"
#include "lang/parser.hpp"
#include "lang/source.hpp"
#include "lang/syntax_schema.hpp"

namespace marionette::lang {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

struct Parsed {
  SourceManager sources;
  std::uint32_t id = 0;
  std::unique_ptr<DiagnosticEngine> diagnostics;
  std::unique_ptr<ast::Script> script;

  const SourceFile& file() const { return sources.file(id); }
  std::vector<std::string> errors() const {
    std::vector<std::string> out;
    for (const auto& d : diagnostics->diagnostics()) {
      const auto lc = file().line_column(d.range.begin);
      out.push_back(std::to_string(lc.line) + ":" + std::to_string(lc.column) + " " + d.code + ": " + d.message);
    }
    return out;
  }
  // The text a range covers.
  std::string text(SourceRange r) const { return file().text().substr(r.begin, r.end - r.begin); }
};

std::unique_ptr<Parsed> parse_text(const std::string& text, ParseOptions options = {}) {
  auto p = std::make_unique<Parsed>();
  p->id = p->sources.add("t.task", text);
  p->diagnostics = std::make_unique<DiagnosticEngine>(p->sources);
  p->script = parse(p->file(), *p->diagnostics, options);
  return p;
}

// The tree of a script that must parse without errors, one statement per line (no final newline).
std::string sx(const std::string& text) {
  auto p = parse_text(text);
  EXPECT_TRUE(p->errors().empty()) << text << "\n" << p->diagnostics->render_all_text();
  std::string s = to_sexpr(*p->script);
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

// A task body statement's tree.
std::string in_task(const std::string& statement) {
  auto p = parse_text("task t {\n" + statement + "\n}\n");
  EXPECT_TRUE(p->errors().empty()) << statement << "\n" << p->diagnostics->render_all_text();
  if (p->script->statements.empty()) return "<none>";
  const auto* task = p->script->statements[0]->as<ast::Task>();
  if (!task || task->body.statements.size() != 1) return "<not one statement>";
  return to_sexpr(*task->body.statements[0]);
}

// An expression's tree.
std::string ex(const std::string& text) {
  SourceManager sources;
  const auto id = sources.add("e.task", text);
  DiagnosticEngine diagnostics(sources);
  auto e = parse_expression(sources.file(id), diagnostics);
  EXPECT_FALSE(diagnostics.has_errors()) << text << "\n" << diagnostics.render_all_text();
  return e ? to_sexpr(*e) : "<null>";
}

std::vector<std::string> errs(const std::string& text) { return parse_text(text)->errors(); }

// ---------------------------------------------------------------------------------------------
// Declarations

TEST(Parser, ImportStatements) {
  EXPECT_EQ(sx("import \"manikins\"\nimport \"./fixtures.task\""),
            "(import \"manikins\")\n(import \"./fixtures.task\")");
}

TEST(Parser, ManikinDeclarations) {
  EXPECT_EQ(sx("manikin op = male50 at (0, -0.55, 0) m facing +y"),
            "(decl manikin op (= male50) (at (vec (num 0) (- (num 0.55)) (num 0) m)) (facing +y))");
  EXPECT_EQ(sx("manikin tall = male50(stature: 1.90 m, mass: 95 kg) at (1, 0, 0) m facing 90 deg feet sliding"),
            "(decl manikin tall (= (call male50 (stature: (num 1.90 m)) (mass: (num 95 kg)))) "
            "(at (vec (num 1) (num 0) (num 0) m)) (facing (num 90 deg)) (feet sliding))");
  EXPECT_EQ(sx("manikin_model male50 { sex \"male\"  stature 1755 mm  mass 78.5 kg }"),
            "(decl manikin_model male50 (block (sex \"male\") (stature (num 1755 mm)) (mass (num 78.5 kg))))");
}

TEST(Parser, EnvironmentDeclarations) {
  EXPECT_EQ(sx("floor z = 0 m"), "(decl floor z (= (num 0 m)))");
  EXPECT_EQ(
      sx("box wall center (0, 0.62, 1.0) m size (2.0, 0.04, 2.0) m rotate (0, 0, 90) deg"),
      "(decl box wall (center (vec (num 0) (num 0.62) (num 1.0) m)) (size (vec (num 2.0) (num 0.04) (num 2.0) m)) "
      "(rotate (vec (num 0) (num 0) (num 90) deg)))");
  EXPECT_EQ(sx("sphere knob center (0.3, 0.5, 1.2) m radius 4 cm"),
            "(decl sphere knob (center (vec (num 0.3) (num 0.5) (num 1.2) m)) (radius (num 4 cm)))");
  EXPECT_EQ(sx("cylinder pipe center (0, 0.5, 0.8) m radius 3 cm length 1 m axis +x"),
            "(decl cylinder pipe (center (vec (num 0) (num 0.5) (num 0.8) m)) (radius (num 3 cm)) (length (num 1 m)) "
            "(axis +x))");
  EXPECT_EQ(sx("capsule strut from (0, 0.5, 0) m to (0, 0.5, 1.2) m radius 2 cm"),
            "(decl capsule strut (from (vec (num 0) (num 0.5) (num 0) m)) (to (vec (num 0) (num 0.5) (num 1.2) m)) "
            "(radius (num 2 cm)))");
  EXPECT_EQ(sx("plane slope point (0, 1, 0) m normal (0, -1, 1)"),
            "(decl plane slope (point (vec (num 0) (num 1) (num 0) m)) (normal (vec (num 0) (- (num 1)) (num 1))))");
  EXPECT_EQ(sx("mesh cab file \"meshes/cab_floor.obj\" scale 1 mm at (0, 0, 0) m"),
            "(decl mesh cab (file \"meshes/cab_floor.obj\") (scale (num 1 mm)) (at (vec (num 0) (num 0) (num 0) m)))");
  EXPECT_EQ(sx("surface truck_floor on cab_floor_box face +z"),
            "(decl surface truck_floor (on cab_floor_box) (face +z))");
  EXPECT_EQ(sx("surface bench point (0.5, 0.5, 0.8) m normal +z"),
            "(decl surface bench (point (vec (num 0.5) (num 0.5) (num 0.8) m)) (normal +z))");
  EXPECT_EQ(sx("fixture socket at (0, 0.60, 1.10) m dir +y up -z type ring"),
            "(decl fixture socket (at (vec (num 0) (num 0.60) (num 1.10) m)) (dir +y) (up -z) (type ring))");
}

TEST(Parser, MaterialDeclarations) {
  EXPECT_EQ(sx("material rubber {\n  E 8 MPa\n  nu 0.48\n  density 1150 kg/m^3\n}"),
            "(decl material rubber (block (E (num 8 MPa)) (nu (num 0.48)) (density (num 1150 kg/m^3))))");
  EXPECT_EQ(sx("material pvc_bundle { EI 0.015 N*m^2  GJ 0.010 N*m^2  EA 4e4 N  linear_density 0.30 kg/m }"),
            "(decl material pvc_bundle (block (EI (num 0.015 N*m^2)) (GJ (num 0.010 N*m^2)) (EA (num 4e4 N)) "
            "(linear_density (num 0.30 kg/m))))");
  EXPECT_EQ(sx("material two { EI1 1 N*m^2; EI2 2 N*m^2 }"),
            "(decl material two (block (EI1 (num 1 N*m^2)) (EI2 (num 2 N*m^2))))");
}

TEST(Parser, CableWithSegmentsAndClips) {
  const std::string text = R"(cable harness {
  segment bundle length 0.9 m section circle(diameter: 16 mm) material pvc_bundle
  segment taped  length 0.5 m section circle(diameter: 18 mm) material taped_bundle
  elements 80
  natural_curvature (0, 1.5, 0) 1/m
  natural_twist 10 deg/m
  clip start at 0 m      fixed pose (0.2, 0.8, 0.45) m dir +x up +z
  clip c1    at 0.45 m   ring sliding
  clip c2    at 0.90 m   ball
  clip tip   at 1.4 m    fixed
})";
  EXPECT_EQ(
      sx(text),
      "(decl cable harness (block "
      "(decl segment bundle (length (num 0.9 m)) (section (call circle (diameter: (num 16 mm)))) (material "
      "pvc_bundle)) "
      "(decl segment taped (length (num 0.5 m)) (section (call circle (diameter: (num 18 mm)))) (material "
      "taped_bundle)) "
      "(elements (num 80)) (natural_curvature (vec (num 0) (num 1.5) (num 0) 1/m)) (natural_twist (num 10 deg/m)) "
      "(decl clip start (at (num 0 m)) (fixed) (pose (vec (num 0.2) (num 0.8) (num 0.45) m)) (dir +x) (up +z)) "
      "(decl clip c1 (at (num 0.45 m)) (ring) (sliding)) (decl clip c2 (at (num 0.90 m)) (ball)) "
      "(decl clip tip (at (num 1.4 m)) (fixed))))");
  auto p = parse_text(text);
  const auto* cable = p->script->statements[0]->as<ast::Declaration>();
  ASSERT_NE(cable, nullptr);
  EXPECT_EQ(cable->decl_kind, ast::DeclKind::cable);
  ASSERT_EQ(cable->nested.size(), 6u);
  EXPECT_EQ(cable->nested[2]->name.name, "start");
  EXPECT_EQ(cable->nested[2]->decl_kind, ast::DeclKind::clip);
  ASSERT_EQ(cable->properties.size(), 3u);
  EXPECT_TRUE(cable->properties[0].in_block);
  EXPECT_EQ(cable->property("elements")->values.size(), 1u);
  EXPECT_EQ(cable->property("length"), nullptr);
}

TEST(Parser, PropertiesOnTheHeaderAndInTheBlock) {
  auto p = parse_text("cable c length 2 m material rubber {\n  section circle(diameter: 1 cm)\n}");
  ASSERT_TRUE(p->errors().empty());
  const auto* cable = p->script->statements[0]->as<ast::Declaration>();
  ASSERT_EQ(cable->properties.size(), 3u);
  EXPECT_FALSE(cable->properties[0].in_block);
  EXPECT_FALSE(cable->properties[1].in_block);
  EXPECT_TRUE(cable->properties[2].in_block);
  EXPECT_EQ(
      to_sexpr(*cable),
      "(decl cable c (length (num 2 m)) (material rubber) (block (section (call circle (diameter: (num 1 cm))))))");
}

TEST(Parser, ClipGroups) {
  EXPECT_EQ(sx("clip_group junction {\n  clips harness.split, branch.root\n  mass 40 g\n  free\n}"),
            "(decl clip_group junction (block (clips (. harness split) (. branch root)) (mass (num 40 g)) (free)))");
  EXPECT_EQ(sx("clip_group connector { clips harness.tip, pigtail.start  pose (0.3, 0.6, 0.9) m dir +x }"),
            "(decl clip_group connector (block (clips (. harness tip) (. pigtail start)) "
            "(pose (vec (num 0.3) (num 0.6) (num 0.9) m)) (dir +x)))");
}

TEST(Parser, PathsAndFrames) {
  EXPECT_EQ(
      sx("path insert = line((0, 0.20, 1.10) m, (0, 0.40, 1.10) m)"),
      "(decl path insert (= (call line (vec (num 0) (num 0.20) (num 1.10) m) (vec (num 0) (num 0.40) (num 1.10) m))))");
  EXPECT_EQ(sx("frame socket_frame = frame(at: (0, 0.6, 1.1) m, dir: +y, up: +z)"),
            "(decl frame socket_frame (= (call frame (at: (vec (num 0) (num 0.6) (num 1.1) m)) (dir: +y) (up: +z))))");
  EXPECT_EQ(sx("frame tilted = frame(at: p, rotate: (0, 30, 90) deg)"),
            "(decl frame tilted (= (call frame (at: p) (rotate: (vec (num 0) (num 30) (num 90) deg)))))");
}

// ---------------------------------------------------------------------------------------------
// Tasks, procs and the core statements

TEST(Parser, TaskWithInstructions) {
  EXPECT_EQ(
      sx("task connect_hose {\n"
         "  grasp hose.handle with right_hand offset (0, 0, -40) mm\n"
         "  move hose.handle along insert tolerance 30 mm -> 1 mm\n"
         "  release both_hands\n"
         "}"),
      "(task connect_hose (block (grasp (. hose handle) right_hand (offset (vec (num 0) (num 0) (- (num 40)) mm))) "
      "(move-along (. hose handle) insert (tolerance (num 30 mm) (num 1 mm))) (release both_hands)))");
}

TEST(Parser, EveryInstruction) {
  EXPECT_EQ(in_task("grasp h.c with left_hand"), "(grasp (. h c) left_hand)");
  EXPECT_EQ(in_task("grasp h.c with op.right_hand free about +z offset (0, 0, 1) cm"),
            "(grasp (. h c) (. op right_hand) (offset (vec (num 0) (num 0) (num 1) cm)) (free-about +z))");
  EXPECT_EQ(in_task("grasp h.c with right_hand free about axis_of(h.c)"),
            "(grasp (. h c) right_hand (free-about (call axis_of (. h c))))");
  EXPECT_EQ(in_task("grasp h.c with right_hand via (0, 0.3, 1.2) m"),
            "(grasp (. h c) right_hand (via (vec (num 0) (num 0.3) (num 1.2) m)))");
  EXPECT_EQ(in_task("grasp h.c with right_hand offset v via p, q"), "(grasp (. h c) right_hand (offset v) (via p q))");
  EXPECT_EQ(in_task("move h.c to socket via (0, 1, 1) m, p tolerance 5 mm -> 1 mm"),
            "(move-to (. h c) socket (tolerance (num 5 mm) (num 1 mm)) (via (vec (num 0) (num 1) (num 1) m) p))");
  EXPECT_EQ(in_task("release both_hands"), "(release both_hands)");
  EXPECT_EQ(in_task("move h.c to socket_frame"), "(move-to (. h c) socket_frame)");
  EXPECT_EQ(in_task("move h.c to (0, 1, 1) m steps 20 tolerance 5 mm -> 1 mm"),
            "(move-to (. h c) (vec (num 0) (num 1) (num 1) m) (tolerance (num 5 mm) (num 1 mm)) (steps (num 20)))");
  EXPECT_EQ(in_task("move h.c along route steps n * 2"), "(move-along (. h c) route (steps (* n (num 2))))");
  EXPECT_EQ(in_task("support left_hand on truck_floor"), "(support left_hand truck_floor)");
  EXPECT_EQ(in_task("support left_hand on bench at (0.5, 0.5, 0.8) m"),
            "(support left_hand bench (at (vec (num 0.5) (num 0.5) (num 0.8) m)))");
  EXPECT_EQ(in_task("snap harness.c1 into clip_a force 50 N"), "(snap (. harness c1) clip_a (force (num 50 N)))");
  EXPECT_EQ(in_task("snap harness.c1 into clip_a force 50 N over 10 mm"),
            "(snap (. harness c1) clip_a (force (num 50 N)) (over (num 10 mm)))");
  EXPECT_EQ(in_task("look at hose.handle"), "(look (. hose handle))");
  EXPECT_EQ(in_task("look at (0, 0.5, 1.6) m"), "(look (vec (num 0) (num 0.5) (num 1.6) m))");
  EXPECT_EQ(in_task("wait 2 s"), "(wait (num 2 s))");
  EXPECT_EQ(in_task("wait 1.5 min"), "(wait (num 1.5 min))");
  EXPECT_EQ(in_task("feedback on"), "(feedback on)");
  EXPECT_EQ(in_task("feedback off"), "(feedback off)");
  EXPECT_EQ(in_task("feet fixed"), "(feet fixed)");
  EXPECT_EQ(in_task("feet sliding"), "(feet sliding)");
}

TEST(Parser, InstructionFields) {
  auto p = parse_text("task t {\n  move a.b to f tolerance 10 mm -> 1 mm steps 4\n  feet sliding\n}");
  ASSERT_TRUE(p->errors().empty());
  const auto& body = p->script->statements[0]->as<ast::Task>()->body.statements;
  const auto* move = body[0]->as<ast::Move>();
  ASSERT_NE(move, nullptr);
  EXPECT_EQ(move->mode, ast::MoveMode::to);
  EXPECT_EQ(p->text(move->clip->range), "a.b");
  EXPECT_EQ(p->text(move->target->range), "f");
  EXPECT_EQ(p->text(move->tolerance_from->range), "10 mm");
  EXPECT_EQ(p->text(move->tolerance_to->range), "1 mm");
  EXPECT_EQ(p->text(move->steps->range), "4");
  EXPECT_EQ(p->text(move->range), "move a.b to f tolerance 10 mm -> 1 mm steps 4");
  const auto* feet = body[1]->as<ast::Feet>();
  ASSERT_NE(feet, nullptr);
  EXPECT_EQ(feet->mode, ast::FeetMode::sliding);
  EXPECT_EQ(p->text(feet->word_range), "sliding");
}

TEST(Parser, ProcsAndCalls) {
  EXPECT_EQ(
      sx("proc clip_in(c, f, push: 50 N) {\n  move c to f tolerance 10 mm -> 1 mm\n  snap c into f force push\n}\n"
         "clip_in(c: harness.c1, f: clip_a)"),
      "(proc clip_in (params c f (push (num 50 N))) (block (move-to c f (tolerance (num 10 mm) (num 1 mm))) "
      "(snap c f (force push))))\n(call clip_in (c: (. harness c1)) (f: clip_a))");
  EXPECT_EQ(sx("proc nothing() {}"), "(proc nothing (params) (block))");
  EXPECT_EQ(in_task("clip_in(c: a.b,\n        f: clip_a)"), "(call clip_in (c: (. a b)) (f: clip_a))");
}

TEST(Parser, LetAssignPrint) {
  EXPECT_EQ(sx("let E = 8 MPa\nlet moduli = [2 MPa, 4 MPa]\ncount = count + 1\nprint \"E = \", E in MPa, \" MPa\""),
            "(let E (num 8 MPa))\n(let moduli (list (num 2 MPa) (num 4 MPa)))\n(assign count (+ count (num 1)))\n"
            "(print \"E = \" (in E MPa) \" MPa\")");
  EXPECT_EQ(sx("let a = 1; let b = 2;"), "(let a (num 1))\n(let b (num 2))");
  EXPECT_EQ(sx("let empty = []\nlet nested = [[1], [2, 3],]"),
            "(let empty (list))\n(let nested (list (list (num 1)) (list (num 2) (num 3))))");
}

TEST(Parser, ForLoops) {
  EXPECT_EQ(sx("for E in moduli { print E }"), "(for E moduli (block (print E)))");
  EXPECT_EQ(sx("for i in 1 .. 3 { print i }"), "(for i (.. (num 1) (num 3)) (block (print i)))");
  EXPECT_EQ(sx("for d in 0 mm .. 20 mm step 5 mm {\n  print d\n}"),
            "(for d (.. (num 0 mm) (num 20 mm) (step (num 5 mm))) (block (print d)))");
  EXPECT_EQ(sx("for m in [male5, male50] {}"), "(for m (list male5 male50) (block))");
}

TEST(Parser, IfElseChainsAreFlat) {
  EXPECT_EQ(
      sx("if E > 10 MPa { print \"stiff\" } else if E > 4 MPa { print \"medium\" } else { print \"soft\" }"),
      "(if (branch (> E (num 10 MPa)) (block (print \"stiff\"))) (branch (> E (num 4 MPa)) (block (print \"medium\"))) "
      "(else (block (print \"soft\"))))");
  EXPECT_EQ(sx("if a {\n} else {\n}"), "(if (branch a (block)) (else (block)))");
  auto p = parse_text("if a { } else if b { } else if c { }");
  const auto* i = p->script->statements[0]->as<ast::If>();
  ASSERT_NE(i, nullptr);
  ASSERT_EQ(i->branches.size(), 3u);
  EXPECT_FALSE(i->else_block.has_value());
  EXPECT_EQ(p->text(i->branches[1].range), "else if b { }");
}

TEST(Parser, Expect) {
  EXPECT_EQ(sx("expect norm(force(hose.handle)) < 200 N"),
            "(expect (< (call norm (call force (. hose handle))) (num 200 N)))");
  EXPECT_EQ(sx("expect norm(force(hose.handle)) ~= 163 N within 5%"),
            "(expect~ (call norm (call force (. hose handle))) (num 163 N) (num 5 %))");
  EXPECT_EQ(sx("expect position(hose.handle).y ~= 0.40 m within 2 mm"),
            "(expect~ (. (call position (. hose handle)) y) (num 0.40 m) (num 2 mm))");
  auto p = parse_text("expect a ~= b within 1 %");
  const auto* e = p->script->statements[0]->as<ast::Expect>();
  ASSERT_TRUE(e && e->is_approx());
  EXPECT_EQ(p->text(e->approx_range), "~=");
}

TEST(Parser, InstructionsAtTopLevelOnlyInSnippets) {
  SourceManager sources;
  const auto id = sources.add("repl", "grasp hose.handle with right_hand\nwait 1 s");
  DiagnosticEngine diagnostics(sources);
  auto s = parse_snippet(sources.file(id), diagnostics);
  EXPECT_FALSE(diagnostics.has_errors());
  EXPECT_EQ(to_sexpr(*s), "(grasp (. hose handle) right_hand)\n(wait (num 1 s))\n");
  ASSERT_EQ(s->statements.size(), 2u);
  EXPECT_EQ(s->statements[1]->kind, ast::StmtKind::wait);
}

TEST(Parser, ResetIsAnInstructionWithoutOperands) {
  EXPECT_EQ(in_task("reset"), "(reset)");
  // `reset` alone is the instruction: a word after it is an error at that word.
  const auto e = errs("task t {\n  reset scene\n}\n");
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0].substr(0, 4), "2:9 ") << e[0];
}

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

// ---------------------------------------------------------------------------------------------
// Errors: exact positions and messages

TEST(ParserErrors, ExpectedAnExpression) {
  EXPECT_THAT(errs("task t {\n  grasp with right_hand\n}"),
              ElementsAre("2:9 syntax: expected the clip to grasp after 'grasp', found 'with'"));
  EXPECT_THAT(errs("let x = \n"), ElementsAre("1:8 syntax: expected an expression, found the end of the line"));
  EXPECT_THAT(errs("let x = 3 +"), ElementsAre("1:12 syntax: expected an expression, found the end of the file"));
  EXPECT_THAT(errs("let x = )"), ElementsAre("1:9 syntax: expected an expression, found ')'"));
  EXPECT_TRUE(errs("let x = a + with").empty());  // contextual words are ordinary names
  EXPECT_THAT(errs("let x = a * to"), ElementsAre("1:13 syntax: expected an expression, found 'to'"));
}

TEST(ParserErrors, UnclosedDelimiterPointsAtTheOpener) {
  auto p = parse_text("let a = 1\nlet b = 2\nlet x = f(1, 2\nlet y = 3\n");
  EXPECT_THAT(p->errors(), ElementsAre("3:15 unclosed-delimiter: expected ')' to close '(' opened at line 3"));
  const auto& d = p->diagnostics->diagnostics()[0];
  ASSERT_EQ(d.notes.size(), 1u);
  EXPECT_EQ(d.notes[0].message, "'(' opened here");
  EXPECT_EQ(p->file().line_column(d.notes[0].range.begin).column, 10u);
  // The failed `let` keeps its name (no value, so no second error where `x` is used); the next
  // line is parsed normally.
  EXPECT_EQ(to_sexpr(*p->script), "(let a (num 1))\n(let b (num 2))\n(let x <error>)\n(let y (num 3))\n");
  EXPECT_EQ(p->diagnostics->render_all_text(),
            "t.task:3:15: error: expected ')' to close '(' opened at line 3\n"
            " 3 | let x = f(1, 2\n"
            "   |               ^\n"
            "t.task:3:10: note: '(' opened here\n"
            " 3 | let x = f(1, 2\n"
            "   |          ^\n");
}

TEST(Parser, ReservedWordsAsMemberNames) {
  EXPECT_EQ(sx("let p = f.at\nlet s = hose.handle.at"), "(let p (. f at))\n(let s (. (. hose handle) at))");
}

TEST(Parser, FloorInAnExpressionIsTheFloorSurface) {
  EXPECT_EQ(sx("task t {\n  support right_foot on floor\n}"), "(task t (block (support right_foot floor)))");
  EXPECT_EQ(sx("floor z = 0 m\nlet f = floor"), "(decl floor z (= (num 0 m)))\n(let f floor)");
}

TEST(ParserErrors, UnclosedBracketsOfEveryKind) {
  EXPECT_THAT(errs("let x = [1, 2\n"),
              ElementsAre("1:14 unclosed-delimiter: expected ']' to close '[' opened at line 1"));
  EXPECT_THAT(errs("let x = (1,\n 2, 3"),
              ElementsAre("2:6 unclosed-delimiter: expected ')' to close '(' opened at line 1"));
  EXPECT_THAT(errs("task t {\n  wait 1 s\n"),
              ElementsAre("2:11 unclosed-delimiter: expected '}' to close '{' opened at line 1"));
  EXPECT_THAT(errs("let x = (1, 2 3)"),
              ElementsAre("1:15 syntax: expected ',' or ')' to close '(' opened at line 1, found '3'"));
  EXPECT_THAT(errs("let x = [1 2]"),
              ElementsAre("1:12 syntax: expected ',' or ']' to close '[' opened at line 1, found '2'"));
}

TEST(ParserErrors, MissingCloseBraceBeforeTheNextTask) {
  EXPECT_THAT(errs("task a {\n  wait 1 s\n\ntask b {\n  wait 2 s\n}\n"),
              ElementsAre("4:1 unclosed-delimiter: expected '}' to close '{' opened at line 1, found 'task'"));
  EXPECT_THAT(errs("cable c {\n  length 1 m\n\nbox b center p size s\n"),
              ElementsAre("4:1 unclosed-delimiter: expected '}' to close '{' opened at line 1, found 'box'"));
  auto p = parse_text("task a {\n  wait 1 s\n\ntask b {\n  wait 2 s\n}\n");
  EXPECT_EQ(to_sexpr(*p->script), "(task a (block (wait (num 1 s))))\n(task b (block (wait (num 2 s))))\n");
}

TEST(ParserErrors, StrayCloseBrace) {
  EXPECT_THAT(errs("let a = 1\n}\nlet b = 2"),
              ElementsAre("2:1 syntax: unexpected '}': there is no open '{' to close"));
}

TEST(ParserErrors, UnknownPropertyWithSuggestion) {
  EXPECT_THAT(errs("cable hose {\n  lenght 1.6 m\n}"),
              ElementsAre("2:3 unknown-property: unknown property 'lenght' for cable; did you mean 'length'?"));
  EXPECT_THAT(errs("box b centre (0, 0, 0) m size (1, 1, 1) m"),
              ElementsAre("1:7 unknown-property: unknown property 'centre' for box; did you mean 'center'?"));
  EXPECT_THAT(errs("box b colour red size (1, 1, 1) m"),
              ElementsAre("1:7 unknown-property: unknown property 'colour' for box; its properties are center, size, "
                          "rotate, friction"));
  EXPECT_THAT(
      errs("cable c length 1 m clip a at 0 m"),
      ElementsAre("1:20 unknown-property: unknown property 'clip' for cable (a 'clip' declaration goes on its own "
                  "line inside the cable's { } block)"));
  EXPECT_THAT(errs("path p = line(a, b) smooth"),
              ElementsAre("1:21 unknown-property: unknown property 'smooth' for path ('path' takes '= EXPR' and no "
                          "properties)"));
  // The rest of the declaration is still read: both unknown properties are reported.
  auto p = parse_text("sphere s centr (0, 0, 0) m radus 1 cm\n");
  EXPECT_THAT(p->errors(),
              ElementsAre("1:10 unknown-property: unknown property 'centr' for sphere; did you mean 'center'?",
                          "1:28 unknown-property: unknown property 'radus' for sphere; did you mean 'radius'?"));
  EXPECT_EQ(to_sexpr(*p->script), "(decl sphere s)\n");
}

TEST(ParserErrors, UnknownUnits) {
  EXPECT_THAT(errs("let x = 12 mmm"), ElementsAre("1:12 unknown-unit: unknown unit 'mmm'; did you mean 'mm'?"));
  EXPECT_THAT(errs("material m { E 8 MPaa }"),
              ElementsAre("1:18 unknown-unit: unknown unit 'MPaa'; did you mean 'MPa'?"));
  EXPECT_THAT(errs("print x in furlong"), ElementsAre("1:12 unknown-unit: unknown unit 'furlong'"));
  EXPECT_THAT(errs("print x in kgg"), ElementsAre("1:12 unknown-unit: unknown unit 'kgg'; did you mean 'kg'?"));
  EXPECT_THAT(errs("print x in 3"), ElementsAre("1:12 syntax: expected a unit after 'in', found '3'"));
  EXPECT_THAT(errs("let x = 2 m^100"), ElementsAre("1:13 syntax: unit exponent '100' is too large (at most 99)"));
  // A name right after a number can only be meant as its unit, even without a close match.
  EXPECT_THAT(errs("let a = 3 inch"), ElementsAre("1:11 unknown-unit: unknown unit 'inch'"));
  // The `let` stays, without its (wrong) value: the checker binds `a` with the error type.
  EXPECT_EQ(to_sexpr(*parse_text("let a = 3 inch\nlet b = a")->script), "(let a <error>)\n(let b a)\n");
  EXPECT_THAT(errs("task t {\n  wait 2 sec\n}"), ElementsAre("2:10 unknown-unit: unknown unit 'sec'"));
  EXPECT_THAT(errs("print max(3 inch, 2)"), ElementsAre("1:13 unknown-unit: unknown unit 'inch'"));
  // ... but not a word that is (close to) a contextual word of the statement.
  EXPECT_THAT(errs("for i in 1 .. 3 stepp 1 {}"),
              ElementsAre("1:17 syntax: expected '{' to begin the loop body, found 'stepp'; did you mean 'step'?"));
  EXPECT_THAT(errs("let a = 3 ovr 2"),
              ElementsAre("1:11 syntax: expected the end of the statement, found 'ovr'; did you mean 'over'?"));
}

TEST(ParserErrors, MissingOpenBraceBeforeALineBreak) {
  // The lines up to the unmatched '}' are taken as the body: one error, nothing cascades.
  auto p = parse_text("task t\n  wait 1 s\n  if a {\n    wait 2 s\n  }\n}\nlet b = 1\n");
  EXPECT_THAT(p->errors(), ElementsAre("1:7 syntax: expected '{' to begin the task body, found the end of the line"));
  EXPECT_EQ(to_sexpr(*p->script),
            "(task t (block (wait (num 1 s)) (if (branch a (block (wait (num 2 s)))))))\n(let b (num 1))\n");
  EXPECT_THAT(errs("proc p(x)\n  print x\n}\n"),
              ElementsAre("1:10 syntax: expected '{' to begin the body of proc 'p', found the end of the line"));
  // No unmatched '}' before the next task: no guess; the lines are read as top-level statements.
  EXPECT_THAT(errs("task t\n  print 1\ntask u {\n}\n"),
              ElementsAre("1:7 syntax: expected '{' to begin the task body, found the end of the line"));
  // Inside a block the '}' may close the enclosing block: no guess either.
  EXPECT_THAT(errs("task t {\n  for i in 1 .. 2\n    print i\n}\n"),
              ElementsAre("2:18 syntax: expected '{' to begin the loop body, found the end of the line"));
}

TEST(ParserErrors, PropertyValues) {
  EXPECT_THAT(errs("manikin op = m50 at p feet walking"),
              ElementsAre("1:28 syntax: expected 'fixed' or 'sliding' after 'feet', found 'walking'"));
  EXPECT_THAT(errs("fixture f at p type hard"),
              ElementsAre("1:21 syntax: expected 'fixed', 'ring' or 'ball' after 'type', found 'hard'"));
  EXPECT_THAT(errs("box b center"),
              ElementsAre("1:13 syntax: expected a value after 'center', found the end of the file"));
  EXPECT_THAT(
      errs("fixture f dir"),
      ElementsAre(
          "1:14 syntax: expected a direction (+x, -y, ... or a vector) after 'dir', found the end of the file"));
  EXPECT_THAT(errs("box b (1, 2, 3) m"),
              ElementsAre("1:7 syntax: expected a property of box (center, size, rotate, friction), found '('"));
  EXPECT_THAT(errs("clip_group g { clips }"), ElementsAre("1:22 syntax: expected a value after 'clips', found '}'"));
}

TEST(ParserErrors, Names) {
  EXPECT_THAT(errs("let to = 3"),
              ElementsAre("1:5 syntax: expected a name after 'let', found 'to', which is a reserved word"));
  EXPECT_THAT(errs("cable 3 {}"), ElementsAre("1:7 syntax: expected a name after 'cable', found '3'"));
  EXPECT_THAT(errs("task {}"), ElementsAre("1:6 syntax: expected a task name after 'task', found '{'"));
  // After '.' a reserved word is a member name (`f.at`, the position of a frame).
  EXPECT_TRUE(errs("print a.at, b.to").empty());
  EXPECT_THAT(errs("print a."), ElementsAre("1:9 syntax: expected a member name after '.', found the end of the file"));
  EXPECT_THAT(errs("print a.3"), ElementsAre("1:9 syntax: expected a member name after '.', found '3'"));
}

TEST(ParserErrors, Statements) {
  EXPECT_THAT(errs("task t {\n  grsp a.b with c\n}"),
              ElementsAre("2:3 syntax: unknown statement 'grsp'; did you mean 'grasp'?"));
  EXPECT_THAT(errs("x + 1"),
              ElementsAre("1:1 syntax: expected a statement; an expression on its own is not one (a statement that "
                          "starts with a name is an assignment 'NAME = ...' or a call 'NAME(...)')"));
  EXPECT_THAT(errs("3 = x"), ElementsAre("1:1 syntax: expected a statement, found '3'"));
  EXPECT_THAT(errs("hose.length = 3 m"),
              ElementsAre("1:1 syntax: cannot assign to 'hose.length': only a name bound with 'let' can be assigned"));
  EXPECT_THAT(errs("if a { }\nelse { }"),
              ElementsAre("2:1 syntax: 'else' must be on the same line as the '}' that closes the 'if' block"));
  EXPECT_THAT(
      errs("else { }"),
      ElementsAre("1:1 syntax: 'else' without 'if' (an 'else' goes on the line of the '}' that closes the if block)"));
  EXPECT_THAT(errs("if a\n{ }"),
              ElementsAre("1:5 syntax: expected '{' after the condition of 'if', found the end of the line"));
  EXPECT_THAT(errs("let x = a ~= b"),
              ElementsAre("1:11 syntax: '~=' is only allowed in 'expect A ~= B within TOLERANCE'"));
  EXPECT_THAT(
      errs("expect a ~= b"),
      ElementsAre("1:14 syntax: expected 'within' and a tolerance after 'expect A ~= B', found the end of the file"));
  EXPECT_THAT(errs("let x = a < b < c"),
              ElementsAre("1:15 syntax: comparisons do not chain: write 'a < b and b < c' instead of 'a < b < c'"));
  EXPECT_THAT(errs("let x = a == not b"),
              ElementsAre("1:14 syntax: expected an expression, found 'not' (put 'not ...' in parentheses here)"));
  EXPECT_THAT(errs("let x = (1, 2)"),
              ElementsAre("1:9 syntax: a vector literal has three components (x, y, z), this one has 2"));
  EXPECT_THAT(errs("let x = (1, 2, 3, 4) m"),
              ElementsAre("1:9 syntax: a vector literal has three components (x, y, z), this one has 4"));
  EXPECT_THAT(errs("let x = f(a,, b)"), ElementsAre("1:13 syntax: expected an argument before ','"));
}

TEST(ParserErrors, InstructionOptions) {
  EXPECT_THAT(errs("task t {\n  grasp a.b with h ofset (0, 0, 1) mm\n}"),
              ElementsAre("2:20 syntax: unknown option 'ofset' for 'grasp'; did you mean 'offset'?"));
  EXPECT_THAT(errs("task t {\n  grasp a.b with h offset v offset w\n}"),
              ElementsAre("2:29 syntax: 'offset' is given twice"));
  EXPECT_THAT(errs("task t {\n  grasp a.b with h via p via q\n}"),
              ElementsAre("2:26 syntax: 'via' is given twice; list every via point after one 'via'"));
  EXPECT_THAT(errs("task t {\n  move a.b along p via q\n}"),
              ElementsAre("2:20 syntax: 'via' is for 'move ... to'; a path after 'along' gives the whole way already"));
  EXPECT_THAT(
      errs("task t {\n  grasp a.b with h via\n}"),
      ElementsAre("2:23 syntax: expected a via point (a length vector) after 'via', found the end of the line"));
  EXPECT_THAT(errs("task t {\n  move a.b along p tolerance 3 mm 1 mm\n}"),
              ElementsAre("2:35 syntax: expected '->' and the final tolerance (tolerance FROM -> TO), found '1'"));
  EXPECT_THAT(errs("task t {\n  move a.b p\n}"),
              ElementsAre("2:12 syntax: expected 'along' or 'to' after the clip, found 'p'"));
  EXPECT_THAT(errs("task t {\n  move a.b to f step 3\n}"),
              ElementsAre("2:17 syntax: unknown option 'step' for 'move'; did you mean 'steps'?"));
  EXPECT_THAT(errs("task t {\n  support h bench\n}"),
              ElementsAre("2:13 syntax: expected 'on' and a surface after the hand, found 'bench'"));
  EXPECT_THAT(errs("task t {\n  snap a.b into f 50 N\n}"),
              ElementsAre("2:19 syntax: expected 'force' and the snap force after the fixture, found '50'"));
  EXPECT_THAT(errs("task t {\n  feedback maybe\n}"),
              ElementsAre("2:12 syntax: expected 'on' or 'off' after 'feedback', found 'maybe'"));
  EXPECT_THAT(errs("task t {\n  feet planted\n}"),
              ElementsAre("2:8 syntax: expected 'fixed' or 'sliding' after 'feet', found 'planted'"));
  EXPECT_THAT(errs("task t {\n  look hose.handle\n}"),
              ElementsAre("2:8 syntax: expected 'at' after 'look', found 'hose'"));
  EXPECT_THAT(errs("task t {\n  wait 2 s now\n}"),
              ElementsAre("2:12 syntax: expected the end of the statement, found 'now'"));
  EXPECT_THAT(errs("task t {\n  grasp a.b with right_hand free +z\n}"),
              ElementsAre("2:34 syntax: expected 'about' after 'free', found '+'"));
}

TEST(ParserErrors, MisplacedStatements) {
  EXPECT_THAT(
      errs("grasp a.b with right_hand"),
      ElementsAre("1:1 misplaced-statement: 'grasp' is an instruction: it is only allowed inside a task or proc"));
  EXPECT_THAT(
      errs("for i in xs {\n  wait 1 s\n}"),
      ElementsAre("2:3 misplaced-statement: 'wait' is an instruction: it is only allowed inside a task or proc"));
  EXPECT_THAT(
      errs("task t {\n  box b center p size s\n}"),
      ElementsAre("2:3 misplaced-statement: declarations are only allowed at the top level of a file, not inside "
                  "a block ('box')"));
  EXPECT_THAT(errs("clip c at 0 m"),
              ElementsAre("1:1 misplaced-statement: a 'clip' declaration belongs inside a cable's { } block"));
  EXPECT_THAT(
      errs("material m {\n  clip c at 0 m\n}"),
      ElementsAre("2:3 misplaced-statement: a 'clip' declaration cannot be inside a material (only inside a cable)"));
  EXPECT_THAT(errs("if a {\n  import \"x\"\n}"),
              ElementsAre("2:3 misplaced-statement: 'import' is only allowed at the top level of a file"));
  EXPECT_THAT(errs("for i in xs {\n  task t {}\n}"),
              ElementsAre("2:3 misplaced-statement: 'task' is only allowed at the top level of a file"));
  // Instructions are fine in for / if inside a task, and in procs.
  EXPECT_TRUE(errs("task t {\n  for i in xs {\n    if a { wait 1 s }\n  }\n}\nproc p() { release h }").empty());
}

TEST(ParserErrors, LexicalErrorsInSourceOrderWithoutCascades) {
  EXPECT_THAT(errs("let a = 1 @ 2\nlet b = \"x\nlet c = (1 mm\nlet d = 2"),
              ElementsAre("1:11 unexpected-character: unexpected character '@'",
                          "2:9 unterminated-string: unterminated string: missing '\"' before the end of the line",
                          "3:14 unclosed-delimiter: expected ')' to close '(' opened at line 3"));
}

TEST(ParserErrors, NoSyntaxErrorOnTopOfALexicalOne) {
  EXPECT_THAT(errs("l\xC3\xA9t x = 1\nlet y = 2 $ 3\nlet z = ("),
              ElementsAre("1:2 unexpected-character: unexpected character '\xC3\xA9' (U+00E9)",
                          "2:11 unexpected-character: unexpected character '$'",
                          "3:10 syntax: expected an expression, found the end of the file"));
}

TEST(ParserErrors, ManyErrorsInOneFileAreAllReported) {
  const std::string text = R"(import "manikins"
manikin op = male50 at (0, -0.55, 0) m facing +y feet stuck
cable hose {
  lenght 1.6 m
  section circle(diameter: 18 mm
  clip base at 0 m fixed pose (0.45, 0.10, 0.95) m dir -x
}
task connect {
  grasp hose.base with
  move hose.base along p tolerance 30 mm -> 1 mm
  wait 2 s 3
  print "done
}
let x = 1 +* 2
)";
  auto p = parse_text(text);
  EXPECT_THAT(p->errors(),
              ElementsAre("2:55 syntax: expected 'fixed' or 'sliding' after 'feet', found 'stuck'",
                          "4:3 unknown-property: unknown property 'lenght' for cable; did you mean 'length'?",
                          "5:33 unclosed-delimiter: expected ')' to close '(' opened at line 5",
                          "9:23 syntax: expected a hand after 'with', found the end of the line",
                          "11:12 syntax: expected the end of the statement, found '3'",
                          "12:9 unterminated-string: unterminated string: missing '\"' before the end of the line",
                          "14:12 syntax: expected an expression, found '*'"));
  // What could be parsed is in the tree.
  EXPECT_EQ(
      to_sexpr(*p->script),
      "(import \"manikins\")\n"
      "(decl cable hose (block (decl clip base (at (num 0 m)) (fixed) (pose (vec (num 0.45) (num 0.10) (num 0.95) m)) "
      "(dir -x))))\n"
      "(task connect (block (move-along (. hose base) p (tolerance (num 30 mm) (num 1 mm))) (wait (num 2 s)) "
      "(print \"done\")))\n"
      "(let x <error>)\n");
}

TEST(ParserErrors, TooManyErrorsStops) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += "let = 1\n";
  auto p = parse_text(text);
  const auto errors = p->errors();
  ASSERT_EQ(errors.size(), kMaxSyntaxErrors + 1);
  EXPECT_EQ(errors[0], "1:5 syntax: expected a name after 'let', found '='");
  EXPECT_EQ(errors.back(), "101:5 too-many-errors: too many errors; stopping here");
}

TEST(ParserErrors, DiagnosticsAddToAnEngineWithEarlierOnes) {
  SourceManager sources;
  const auto a = sources.add("a.task", "let = 1\n");
  const auto b = sources.add("b.task", "let y = \n");
  DiagnosticEngine d(sources);
  parse(sources.file(a), d);
  parse(sources.file(b), d);
  ASSERT_EQ(d.diagnostics().size(), 2u);
  EXPECT_EQ(d.diagnostics()[1].range.file, b);
  EXPECT_THAT(d.render_all_text(), HasSubstr("b.task:1:8: error: expected an expression, found the end of the line"));
}

// ---------------------------------------------------------------------------------------------
// Limits and robustness

std::string nested_parens(int n) { return "let x = " + std::string(n, '(') + "a" + std::string(n, ')') + "\n"; }

TEST(ParserLimits, ParenthesesNestUpTo256) {
  EXPECT_TRUE(errs(nested_parens(255)).empty());
  EXPECT_THAT(
      errs(nested_parens(256)),
      ElementsAre("1:265 nesting-too-deep: nesting too deep: blocks and expressions may nest at most 256 levels"));
  // Far deeper input: one diagnostic, no crash, the next statement still parsed.
  auto p = parse_text(nested_parens(200000) + "let y = 1\n");
  EXPECT_EQ(p->errors().size(), 1u);
  EXPECT_EQ(to_sexpr(*p->script), "(let x <error>)\n(let y (num 1))\n");
}

TEST(ParserLimits, BlocksAndExpressionsCountTogether) {
  std::string text = "task t {\n";
  for (int i = 0; i < 200; ++i) text += "if a {\n";
  text += "print " + std::string(60, '(') + "a" + std::string(60, ')') + "\n";
  for (int i = 0; i < 200; ++i) text += "}\n";
  text += "}\n";
  const auto errors = errs(text);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("nesting-too-deep"));
  std::string deep_blocks = "task t {\n";
  for (int i = 0; i < 100000; ++i) deep_blocks += "if a {\n";
  EXPECT_EQ(errs(deep_blocks).size(), 2u);  // too deep, and the outer block is never closed
}

TEST(ParserLimits, LongOperatorChainsAreBoundedToo) {
  auto chain = [](int n, const char* op) {
    std::string t = "let x = a";
    for (int i = 1; i < n; ++i) t += std::string(" ") + op + " a";
    return t + "\n";
  };
  EXPECT_TRUE(errs(chain(256, "+")).empty());
  EXPECT_THAT(
      errs(chain(257, "+")),
      ElementsAre("1:1031 nesting-too-deep: nesting too deep: blocks and expressions may nest at most 256 levels"));
  EXPECT_EQ(errs(chain(100000, "^")).size(), 1u);
  EXPECT_EQ(errs(chain(100000, "and")).size(), 1u);
  std::string members = "let x = a";
  for (int i = 0; i < 100000; ++i) members += ".b";
  EXPECT_EQ(errs(members).size(), 1u);
  EXPECT_EQ(errs("let x = " + std::string(100000, '-') + "a").size(), 1u);
  EXPECT_EQ(errs("let x = " + std::string(100000, '[')).size(), 1u);
}

TEST(ParserLimits, LongFlatInputsAreFine) {
  std::string list = "let x = [";
  for (int i = 0; i < 50000; ++i) list += "1 mm, ";
  list += "2 mm]\n";
  auto p = parse_text(list);
  EXPECT_TRUE(p->errors().empty());
  EXPECT_EQ(p->script->statements[0]->as<ast::Let>()->value->as<ast::ListLiteral>()->elements.size(), 50001u);
  std::string chain = "task t {\n  if a { wait 1 s }";
  for (int i = 0; i < 20000; ++i) chain += " else if b { wait 1 s }";
  chain += "\n}\n";
  auto q = parse_text(chain);
  EXPECT_TRUE(q->errors().empty());
  EXPECT_EQ(q->script->statements[0]->as<ast::Task>()->body.statements[0]->as<ast::If>()->branches.size(), 20001u);
}

TEST(ParserLimits, ManyMegabytesParseInLinearTime) {
  std::string unit = R"(cable hose {
  length 1.6 m
  section hollow_circle(outer: 24 mm, inner: 16 mm)
  clip base at 0 m fixed pose (0.45, 0.10, 0.95) m dir -x
}
task connect_hose {
  grasp hose.handle with right_hand offset (0, 0, -40) mm
  move hose.handle along insert tolerance 30 mm -> 1 mm
  expect norm(force(hose.handle)) ~= 163 N within 5%
}
)";
  std::string text;
  while (text.size() < 2'000'000) text += unit;
  const auto start = std::chrono::steady_clock::now();
  auto p = parse_text(text);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(p->errors().empty());
  EXPECT_EQ(p->script->statements.size(), 2 * (text.size() / unit.size()));
  EXPECT_LT(seconds, 30.0);  // a generous bound on a loaded machine; ~1 s typically
}

TEST(ParserRobustness, GarbageNeverCrashes) {
  std::mt19937 rng(12345);
  const std::string alphabet = "abxyz019 .,:;()[]{}+-*/^%<>=!~\"#\n\t\\@mMNkg_";
  for (int round = 0; round < 400; ++round) {
    std::string text;
    const int n = static_cast<int>(rng() % 400);
    for (int i = 0; i < n; ++i) {
      if (rng() % 50 == 0) {
        text += static_cast<char>(rng() % 256);
      } else {
        text += alphabet[rng() % alphabet.size()];
      }
    }
    auto p = parse_text(text);
    ASSERT_NE(p->script, nullptr);
    for (const auto& d : p->diagnostics->diagnostics()) {
      EXPECT_LE(d.range.begin, d.range.end);
      EXPECT_LE(d.range.end, text.size());
      EXPECT_FALSE(d.code.empty());
    }
  }
}

TEST(ParserRobustness, MutatedScriptsNeverCrash) {
  const std::string base = R"(import "manikins"
manikin op = male50 at (0, -0.55, 0) m facing +y
cable hose {
  length 1.6 m
  material rubber(E: 8 MPa)
  clip handle at 1.6 m fixed pose (0.00, 0.20, 1.10) m dir +y
}
path insert = line((0, 0.20, 1.10) m, (0, 0.40, 1.10) m)
proc p(c, f: 2 N) { snap c into f force f over 1 mm }
task connect_hose {
  grasp hose.handle with right_hand offset (0, 0, -40) mm free about +z
  move hose.handle along insert tolerance 30 mm -> 1 mm steps 10
  for i in 1 .. 3 step 1 { if i > 1 and not (i == 2) { wait 1 s } else { look at hose.handle } }
  expect norm(force(hose.handle)) ~= 163 N within 5%
  print [1, 2][0] in mm, "x\n"
  release both_hands
}
)";
  std::mt19937 rng(777);
  for (int round = 0; round < 1500; ++round) {
    std::string text = base;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0: text.erase(at, 1 + rng() % 3); break;
        case 1: text.insert(at, 1, "(){}[],.:;\"#\n+-"[rng() % 16]); break;
        default: text[at] = static_cast<char>(rng() % 128); break;
      }
    }
    auto p = parse_text(text);
    ASSERT_NE(p->script, nullptr);
  }
}

}  // namespace
}  // namespace marionette::lang
