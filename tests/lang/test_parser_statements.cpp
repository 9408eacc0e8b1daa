// Parser: every declaration, statement and instruction of docs/language.md to its tree (as
// S-expressions); helpers in parser_test_util.hpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "lang/ast.hpp"
#include "lang/ast_printer.hpp"
#include "lang/diagnostics.hpp"
#include "lang/parser.hpp"
#include "lang/parser/internal/parser.hpp"
#include "lang/source.hpp"
#include "lang/token.hpp"
#include "tests/lang/parser_test_util.hpp"

namespace marionette::lang {
namespace {

using namespace parser_testing;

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

TEST(Parser, TheSceneDeclaration) {
  EXPECT_EQ(sx("scene workcell friction 0.45"), "(decl scene workcell (friction (num 0.45)))");
  EXPECT_EQ(sx("scene workcell {\n  friction 0.45\n}"), "(decl scene workcell (block (friction (num 0.45))))");
  EXPECT_EQ(sx("scene bare"), "(decl scene bare)");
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

// The keyword table (token.hpp's MARIONETTE_KEYWORDS, role `instruction`) and the nodes (ast.hpp's
// Instruction) agree: every instruction keyword begins a statement that is an instruction, and every
// other statement is not one. A new instruction keyword fails this test until it has a line here.
TEST(Parser, InstructionKeywordsAndNodesAgree) {
  const std::string body =
      "grasp h.c with left_hand\n  release left_hand\n  move h.c to f\n  support left_hand on s\n"
      "  snap h.c into f force 5 N\n  look at h.c\n  wait 1 s\n  feedback on\n  feet fixed\n  reset\n"
      "  let x = 1\n  x = 2\n  print x\n  expect x > 1\n  p(x)\n  for i in [1] { }\n  if x > 1 { }";
  auto p = parse_text("task t {\n  " + body + "\n}\n");
  ASSERT_TRUE(p->errors().empty()) << p->diagnostics->render_all_text();
  const auto* task = p->script->statements.at(0)->as<ast::Task>();
  ASSERT_NE(task, nullptr);
  std::set<std::string> instructions;
  for (const auto& st : task->body.statements) {
    const std::string word = p->text(st->range).substr(0, p->text(st->range).find(' '));
    const auto kind = keyword_kind(word);
    const bool instruction_keyword = kind && keyword(*kind)->role == KeywordRole::instruction;
    EXPECT_EQ(ast::is_instruction(*st), instruction_keyword) << word;
    if (instruction_keyword) instructions.insert(word);
  }
  std::set<std::string> table;
  for (const Keyword& k : keywords()) {
    if (k.role == KeywordRole::instruction) table.emplace(k.spelling);
  }
  EXPECT_EQ(instructions, table);
}

// Every instruction keyword of the table has its parse function in lang/parser/instructions.cpp,
// and no other keyword has one (the parser dispatches on the keyword's role to that table).
TEST(Parser, EveryInstructionKeywordHasAParseFunction) {
  for (const Keyword& k : keywords()) {
    EXPECT_EQ(parsing::Parser::has_instruction_parser(k.kind), k.role == KeywordRole::instruction) << k.spelling;
  }
}

}  // namespace
}  // namespace marionette::lang
