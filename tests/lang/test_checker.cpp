// The checker (lang/checker.hpp): each kind of check, with its exact message, code and position.
#include <gtest/gtest.h>

#include "lang/checker.hpp"
#include "tests/lang/check_test_util.hpp"

namespace marionette::lang {
namespace {

using testing::check_text;

// A valid scene of 13 lines; tests append their lines from line 14 on.
const std::string kScene =
    "import \"manikins\"\n"
    "import \"materials\"\n"
    "manikin op = male50 at (0, -0.55, 0) m facing +y\n"
    "floor z = 0 m\n"
    "cable hose {\n"
    "  length 1.6 m\n"
    "  section hollow_circle(outer: 24 mm, inner: 16 mm)\n"
    "  material rubber(E: 8 MPa)\n"
    "  clip base   at 0 m    fixed pose (0.45, 0.10, 0.95) m dir -x\n"
    "  clip handle at 1.6 m  fixed pose (0.00, 0.20, 1.10) m dir +y\n"
    "}\n"
    "path insert = line((0, 0.20, 1.10) m, (0, 0.40, 1.10) m)\n"
    "fixture socket at (0, 0.6, 1.1) m dir +y\n";

testing::CheckResult scene(const std::string& more) { return check_text(kScene + more); }

TEST(Checker, ValidSceneIsClean) {
  auto r = scene(
      "task connect {\n"
      "  grasp hose.handle with right_hand offset (0, 0, -40) mm\n"
      "  grasp hose.handle with left_hand offset (0, 0, 40) mm\n"
      "  move hose.handle along insert tolerance 30 mm -> 1 mm steps 20\n"
      "  snap hose.handle into socket force 50 N over 10 mm\n"
      "  expect norm(force(hose.handle)) < 200 N\n"
      "  expect norm(force(hose.handle)) ~= 163 N within 5%\n"
      "  expect position(hose.handle).y ~= 0.40 m within 2 mm\n"
      "  print norm(force(hose.handle)) in N, \" N\"\n"
      "  release both_hands\n"
      "}\n");
  EXPECT_CLEAN(r);
  EXPECT_EQ(r.program.tasks.size(), 1u);
  EXPECT_EQ(r.program.modules.size(), 3u);
}

TEST(Checker, UnknownNameWithSuggestion) {
  auto r = scene("path p2 = line((0, 0, 0) m, (1, 0, 0) m)\nlet q = insrt\n");
  EXPECT_DIAG(r, "unknown-name", "unknown name 'insrt'; did you mean 'insert'?", 15, 9);
}

// A declaration cut short by a syntax error keeps its name: its uses are not "unknown names", and
// no property is asked for that the error may have swallowed. The syntax errors are all that is
// reported.
TEST(Checker, ADeclarationCutShortByASyntaxErrorCausesNoCascade) {
  auto r = check_text(
      "import \"manikins\"\nimport \"materials\"\n"
      "manikin op = male50 at (0, 0, 0) m facing\n"
      "cable hose {\n  section circle(diameter = 18 mm)\n  material rubber\n  length 1 m\n"
      "  clip a at 0 m fixed pose (0.3, 0.3, 1.0) m dir +y\n}\n"
      "task t {\n  grasp hose.a with op.right_hand\n  release op.right_hand\n}\n");
  ASSERT_EQ(r.all().size(), 2u) << r.text();
  EXPECT_EQ(r.count("syntax"), 2u) << r.text();
  EXPECT_EQ(r.all()[0].message,
            "expected a direction (+x, -y, ... or a vector) after 'facing', found the end of the line");
  EXPECT_EQ(r.all()[1].message.substr(0, 39), "a named argument is written with ':', n");
  EXPECT_EQ(r.count("unknown-name"), 0u);
  EXPECT_EQ(r.count("missing-property"), 0u);
  // Without the syntax error the missing section is reported: the suppression is the error's.
  auto whole = check_text(
      "import \"materials\"\ncable hose {\n  material rubber\n  length 1 m\n"
      "  clip a at 0 m fixed pose (0.3, 0.3, 1.0) m dir +y\n}\n");
  EXPECT_EQ(whole.count("missing-property"), 1u) << whole.text();
}

// `name = value` in a call is a named argument written with the wrong sign.
TEST(Checker, ANamedArgumentWithAnEqualsSignIsExplained) {
  auto r = check_text("import \"materials\"\nlet s = circle(diameter = 18 mm)\n");
  EXPECT_DIAG(r, "syntax",
              "a named argument is written with ':', not '=': 'diameter: ...' (as in circle(diameter: 10 mm))", 2, 25);
}

TEST(Checker, UnknownNameHintsAtClip) {
  auto r = scene("let q = position(handle)\n");
  EXPECT_DIAG(r, "unknown-name", "unknown name 'handle'; did you mean 'hose.handle'?", 14, 18);
}

TEST(Checker, UnknownClipInCable) {
  auto r = scene("task t {\n  grasp hose.handel with right_hand\n}\n");
  EXPECT_DIAG(r, "unknown-clip", "unknown clip 'handel' in cable 'hose'; did you mean 'handle'?", 15, 14);
}

TEST(Checker, ClipOfAnotherCable) {
  auto r = scene(
      "cable wire { length 1 m  material taped_bundle\n"
      "  clip tip at 1 m\n"
      "}\n"
      "task t {\n  grasp hose.tip with right_hand\n}\n");
  EXPECT_DIAG(r, "wrong-cable", "clip 'tip' belongs to cable 'wire', not to 'hose'", 18, 14);
}

// The diagnostic `code` has one note, `message`, pointing at line `line`.
void expect_one_note(const testing::CheckResult& r, const std::string& code, const std::string& message,
                     std::uint32_t line) {
  const Diagnostic* d = r.find(code);
  ASSERT_NE(d, nullptr) << r.text();
  ASSERT_EQ(d->notes.size(), 1u) << r.text();
  EXPECT_EQ(d->notes[0].message, message);
  EXPECT_EQ(r.sources->file(d->notes[0].range.file).line_column(d->notes[0].range.begin).line, line);
}

TEST(Checker, DuplicateDeclarationWithNote) {
  auto r = scene("fixture socket at (0, 0, 1) m\n");
  EXPECT_DIAG(r, "duplicate-declaration", "duplicate declaration of 'socket'; first declared at line 13", 14, 9);
  expect_one_note(r, "duplicate-declaration", "first declaration of 'socket'", 13);
}

TEST(Checker, DuplicateOfImportedName) {
  auto r = scene("material rubber { E 1 MPa  nu 0.4  density 1000 kg/m^3 }\n");
  EXPECT_DIAG(r, "duplicate-declaration",
              "duplicate declaration of 'rubber'; first declared at <stdlib>/materials.task:1", 14, 10);
}

TEST(Checker, ASecondSceneNamesTheFirst) {
  auto r = scene("scene workcell friction 0.4\nscene other friction 0.5\n");
  EXPECT_DIAG(r, "duplicate-scene", "second scene declaration; the first is at line 14", 15, 7);
  expect_one_note(r, "duplicate-scene", "the first scene declaration, 'workcell'", 14);
  // The same name twice: the duplicate declaration says it all.
  auto same = scene("scene workcell\nscene workcell\n");
  EXPECT_DIAG(same, "duplicate-declaration", "duplicate declaration of 'workcell'; first declared at line 14", 15, 7);
  EXPECT_EQ(same.all().size(), 1u) << same.text();
}

TEST(Checker, ASecondSceneAcrossAnImportNamesTheImportedOne) {
  auto stdlib = testing::small_stdlib();
  stdlib["cell"] = "# the cell's defaults\nscene cell friction 0.4\n";
  auto r = check_text("import \"cell\"\nscene mine friction 0.5\n", stdlib);
  EXPECT_DIAG(r, "duplicate-scene", "second scene declaration; the first is at <stdlib>/cell.task:2", 2, 7);
  EXPECT_CLEAN(check_text("import \"cell\"\nfloor z = 0 m\n", stdlib));
}

TEST(Checker, TheSceneNameIsNotAValue) {
  auto r = scene("scene workcell friction 0.4\nlet w = workcell\nprint workcell.friction\n");
  EXPECT_EQ(r.count("type-mismatch"), 2u) << r.text();
  const Diagnostic* d = r.find("type-mismatch");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->message, "'workcell' names the scene declaration (its scene-wide defaults), not a value");
  EXPECT_EQ(r.position(*d).line, 15u);
  EXPECT_EQ(r.position(*d).column, 9u);
  EXPECT_EQ(r.all().size(), 2u) << r.text();  // nothing more about the member
  auto call = scene("scene workcell\nlet w = workcell(friction: 0.2)\n");
  EXPECT_EQ(call.count("not-callable"), 1u) << call.text();
}

TEST(Checker, DuplicateLetInOneBlockButShadowingAllowed) {
  auto r = scene("let a = 1\nlet a = 2\ntask t {\n  let a = 3 m\n  print a\n}\n");
  EXPECT_DIAG(r, "duplicate-declaration", "duplicate declaration of 'a'; first declared at line 14", 15, 5);
}

TEST(Checker, DimensionMismatchInAddition) {
  auto r = scene("let x = 1 m + 2 N\n");
  EXPECT_DIAG(r, "dimension-mismatch", "cannot add length (m) and force (N)", 14, 13);
}

TEST(Checker, AMismatchByAnAngleOnlySaysHowToDropTheAngle) {
  // G*J * angle / L is a torque times rad: angle is a dimension of its own.
  auto r = scene("let t = 1.5 N*m^2 * (30 deg) / 1 m\nlet ok = t > 1 N*m\n");
  EXPECT_DIAG(r, "dimension-mismatch",
              "cannot compare kg*m^2*rad/s^2 and torque (N*m); they differ only by an angle (a dimension of its "
              "own): divide the angle by 1 rad to use it as a plain number, e.g. (30 deg / 1 rad)",
              15, 12);
  auto fine = scene("let t = 1.5 N*m^2 * (30 deg / 1 rad) / 1 m\nlet ok = t > 1 N*m\n");
  EXPECT_CLEAN(fine);
}

TEST(Checker, DimensionMismatchNamesBoth) {
  auto r = scene("let x = 3 N*m - 2 kg/m^3\n");
  EXPECT_DIAG(r, "dimension-mismatch", "cannot subtract torque (N*m) and density (kg/m^3)", 14, 15);
}

TEST(Checker, LengthWhereForceExpected) {
  auto r = scene("task t {\n  grasp hose.handle with right_hand\n  snap hose.handle into socket force 5 mm\n}\n");
  EXPECT_DIAG(r, "dimension-mismatch", "the snap force expects force (N), found length (m)", 16, 38);
}

TEST(Checker, PropertyDimension) {
  auto r = scene("sphere knob center (0, 0, 1) m radius 4 N\n");
  EXPECT_DIAG(r, "dimension-mismatch", "property 'radius' expects length (m), found force (N)", 14, 39);
}

TEST(Checker, WrongTypes) {
  auto r = scene("task t {\n  move hose.handle to insert\n  snap hose.handle into hose.base force 1 N\n}\n");
  EXPECT_EQ(r.count("type-mismatch"), 2u) << r.text();
  EXPECT_NE(r.text().find("move ... to expects a frame, a point (length vector) or a fixture, found a path 'insert'"),
            std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("snap ... into expects a fixture, found a clip 'hose.base'"), std::string::npos) << r.text();
}

TEST(Checker, ViaPointsAreLengthVectors) {
  auto r = scene("task t {\n  grasp hose.handle with right_hand via \"up\"\n}\n");
  EXPECT_DIAG(r, "type-mismatch", "a via point of 'grasp' expects a vector of length (m), found a string", 15, 41);
  auto m = scene(
      "task t {\n  grasp hose.handle with right_hand\n  move hose.handle to socket via (0, 0.3, 1.2) m, 2 N\n}\n");
  EXPECT_EQ(m.count("dimension-mismatch") + m.count("type-mismatch"), 1u) << m.text();
  EXPECT_NE(m.text().find("a via point of 'move ... to'"), std::string::npos) << m.text();
  EXPECT_EQ(scene("task t {\n  grasp hose.handle with right_hand via (0, 0.3, 1.3) m, (0, 0.25, 1.2) m\n  move "
                  "hose.handle to socket via (0, 0.5, 1.2) m\n}\n")
                .all()
                .size(),
            0u);
}

TEST(Checker, StringWhereNumberExpected) {
  auto r = scene("box b center (0, 0, 0) m size \"big\"\n");
  EXPECT_DIAG(r, "type-mismatch", "property 'size' expects a vector of length (m), found a string", 14, 31);
}

TEST(Checker, FacingNeedsAnAngle) {
  auto r = check_text("import \"manikins\"\nmanikin op = male50 at (0, 0, 0) m facing 90 m\n");
  EXPECT_DIAG(r, "dimension-mismatch", "property 'facing' expects an axis (+x, -y, ...) or an angle, found length (m)",
              2, 43);
  auto ok = check_text("import \"manikins\"\nmanikin op = male50 at (0, 0, 0) m facing 90 deg\n");
  EXPECT_CLEAN(ok);
}

TEST(Checker, TrigTakesAngles) {
  auto r = scene("let a = sin(2 m)\nlet b = sin(30 deg)\nlet c = atan2(1 m, 2 m) in deg\n");
  EXPECT_DIAG(r, "dimension-mismatch", "'sin' expects angle (rad), found length (m)", 14, 13);
}

TEST(Checker, UnknownAndMissingNamedArguments) {
  auto r = scene("let s = hollow_circle(outer: 20 mm, iner: 10 mm)\n");
  EXPECT_DIAG(r, "unknown-argument", "'hollow_circle' has no parameter 'iner'; did you mean 'inner'?", 14, 37);
  // 'inner' is not reported missing as well: the did-you-mean already points at it.
  EXPECT_EQ(r.count("missing-argument"), 0u) << r.text();
  auto missing = scene("let s = hollow_circle(outer: 20 mm)\n");
  EXPECT_DIAG(missing, "missing-argument", "'hollow_circle' is missing the argument 'inner'", 14, 9);
}

TEST(Checker, DuplicateNamedArgument) {
  auto r = scene("let s = circle(diameter: 2 mm, diameter: 3 mm)\n");
  EXPECT_DIAG(r, "duplicate-argument", "argument 'diameter' is given twice", 14, 32);
}

TEST(Checker, PositionalWhereNamed) {
  auto r = scene("let s = circle(2 mm)\n");
  EXPECT_DIAG(r, "unnamed-argument", "the arguments of 'circle' are named: circle(diameter: ...)", 14, 16);
}

TEST(Checker, ArgumentCount) {
  auto r = scene("path p = line((0, 0, 0) m)\n");
  EXPECT_DIAG(r, "argument-count", "'line' takes 2 arguments, found 1", 14, 10);
}

TEST(Checker, ClipArcLengthOutsideCable) {
  auto r = check_text(
      "import \"materials\"\n"
      "cable c {\n"
      "  length 1.6 m\n"
      "  section circle(diameter: 10 mm)\n"
      "  material rubber\n"
      "  clip tip at 1800 mm\n"
      "  clip neg at -1 cm\n"
      "}\n");
  EXPECT_EQ(r.count("out-of-range"), 2u) << r.text();
  EXPECT_NE(
      r.text().find("test.task:6:15: error: arc length 1.8 m of clip 'tip' lies outside [0, 1.6 m], the length of "
                    "cable 'c'"),
      std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("arc length -0.01 m of clip 'neg'"), std::string::npos) << r.text();
}

TEST(Checker, ClipArcLengthFromConstantLet) {
  auto r = check_text(
      "import \"materials\"\n"
      "let L = 1 m\n"
      "let half = L / 2\n"
      "cable c { length L  section circle(diameter: 10 mm)  material rubber\n"
      "  clip mid at half + 600 mm\n"
      "}\n");
  EXPECT_DIAG(r, "out-of-range", "arc length 1.1 m of clip 'mid' lies outside [0, 1 m], the length of cable 'c'", 5,
              15);
}

TEST(Checker, AssignedLetIsNotConstant) {
  // `L` is reassigned, so its value is not known before the run: no range check.
  auto r = check_text(
      "import \"materials\"\n"
      "let L = 1 m\n"
      "L = 3 m\n"
      "cable c { length 2 m  section circle(diameter: 10 mm)  material rubber\n"
      "  clip mid at L\n"
      "}\n");
  EXPECT_CLEAN(r);
}

TEST(Checker, ClipLengthFromSegments) {
  auto r = check_text(
      "import \"materials\"\n"
      "cable h {\n"
      "  segment a length 0.9 m section circle(diameter: 16 mm) material taped_bundle\n"
      "  segment b length 0.5 m material taped_bundle\n"
      "  clip tip at 1.5 m\n"
      "}\n");
  EXPECT_DIAG(r, "out-of-range", "arc length 1.5 m of clip 'tip' lies outside [0, 1.4 m], the length of cable 'h'", 5,
              15);
}

TEST(Checker, SegmentLengthMismatch) {
  auto r = check_text(
      "import \"materials\"\n"
      "cable h {\n"
      "  length 2 m\n"
      "  segment a length 0.9 m material taped_bundle\n"
      "  segment b length 0.5 m material taped_bundle\n"
      "}\n");
  EXPECT_DIAG(r, "segment-length-mismatch",
              "the length of cable 'h' (2 m) differs from the sum of its segments (1.4 m)", 3, 10);
}

TEST(Checker, TwoLockedClipsAtOneArcLength) {
  auto r = check_text(
      "import \"materials\"\n"
      "cable c { length 1 m  material taped_bundle\n"
      "  clip a at 0.5 m\n"
      "  clip b at 500 mm ring\n"
      "  clip s at 0.5 m sliding\n"
      "}\n");
  EXPECT_DIAG(r, "duplicate-clip-position", "clip 'b' and clip 'a' are both locked at arc length 0.5 m", 4, 13);
}

TEST(Checker, ClipWithTwoTypes) {
  auto r =
      check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle\n  clip a at 0 m fixed ring\n}\n");
  EXPECT_DIAG(r, "conflicting-properties", "clip 'a' has two types, 'fixed' and 'ring'; give one of fixed, ball, ring",
              3, 23);
}

TEST(Checker, PoissonRatioRange) {
  auto r = check_text("material m { E 1 MPa  nu 0.5  density 1000 kg/m^3 }\n");
  EXPECT_DIAG(r, "out-of-range", "property 'nu' (Poisson's ratio) must lie in (-1, 0.5); found 0.5", 1, 26);
  auto ok = check_text("material m { E 1 MPa  nu -0.2  density 1000 kg/m^3 }\n");
  EXPECT_CLEAN(ok);
}

TEST(Checker, NonPositiveQuantities) {
  auto r = check_text(
      "material m { E 0 MPa  nu 0.3  density -1 kg/m^3 }\n"
      "sphere s center (0, 0, 0) m radius -2 cm\n"
      "material e { EI 0 N*m^2  GJ 1 N*m^2  EA 1 N  linear_density 0.1 kg/m }\n");
  EXPECT_EQ(r.count("out-of-range"), 4u) << r.text();
  EXPECT_NE(r.text().find("test.task:1:16: error: property 'E' must be positive; found 0 Pa"), std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("test.task:1:39: error: property 'density' must be positive; found -1 kg/m^3"),
            std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("test.task:2:36: error: property 'radius' must be positive; found -0.02 m"),
            std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("property 'EI' must be positive; found 0 N*m^2"), std::string::npos) << r.text();
}

TEST(Checker, InnerNotLessThanOuter) {
  auto r = check_text("let s = hollow_circle(outer: 16 mm, inner: 24 mm)\n");
  EXPECT_DIAG(r, "out-of-range",
              "the inner diameter of 'hollow_circle' must be smaller than the outer; found 0.024 m >= 0.016 m", 1, 44);
}

TEST(Checker, ElementsFromTwoToTheSolversLimit) {
  auto r = check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle  elements 1 }\n");
  EXPECT_DIAG(r, "out-of-range", "property 'elements' must be an integer from 2 to 100000; found 1", 2, 55);
  auto big = check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle  elements 100001 }\n");
  EXPECT_DIAG(big, "out-of-range", "property 'elements' must be an integer from 2 to 100000; found 100001", 2, 55);
  auto most = check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle  elements 100000 }\n");
  EXPECT_EQ(most.count("out-of-range"), 0u) << most.text();
  auto frac = check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle  elements 2.5 }\n");
  EXPECT_EQ(frac.count("out-of-range"), 1u) << frac.text();
}

TEST(Checker, ClipGroupWithoutClips) {
  auto r = check_text("clip_group junction { mass 40 g  free }\n");
  EXPECT_DIAG(r, "empty-clip-group", "clip group 'junction' has no clips; give them with 'clips cable.clip, ...'", 1,
              12);
}

TEST(Checker, ClipGroupChecksItsClips) {
  auto r = scene(
      "cable w { length 1 m  material taped_bundle\n  clip root at 0 m\n}\n"
      "clip_group j { clips hose.base, w.root, w.rot  free }\n");
  EXPECT_DIAG(r, "unknown-clip", "unknown clip 'rot' in cable 'w'; did you mean 'root'?", 17, 43);
}

TEST(Checker, MixingMaterialForms) {
  auto r = check_text("material m { E 8 MPa  nu 0.3  density 1000 kg/m^3  EA 4e4 N }\n");
  EXPECT_DIAG(r, "conflicting-properties",
              "material 'm' mixes the isotropic form (E, nu, density) and the effective form (EI, GJ, EA, "
              "linear_density); use one",
              1, 52);
}

TEST(Checker, OverrideOfTheOtherForm) {
  auto r = check_text("import \"materials\"\nlet m = taped_bundle(E: 3 MPa)\n");
  EXPECT_DIAG(r, "conflicting-properties", "material 'taped_bundle' is of the effective form; it cannot be given 'E'",
              2, 22);
}

TEST(Checker, IsotropicMaterialNeedsSection) {
  auto r = check_text("import \"materials\"\ncable c { length 1 m  material rubber }\n");
  EXPECT_DIAG(r, "missing-property", "cable 'c' needs a 'section': its material 'rubber' is given by E, nu and density",
              2, 7);
  auto effective = check_text("import \"materials\"\ncable c { length 1 m  material taped_bundle }\n");
  EXPECT_CLEAN(effective);
}

TEST(Checker, MissingRequiredProperties) {
  auto r = check_text("sphere s center (0, 0, 0) m\nmaterial m { E 1 MPa  nu 0.3 }\n");
  EXPECT_EQ(r.count("missing-property"), 2u) << r.text();
  EXPECT_NE(r.text().find("test.task:1:8: error: sphere 's' is missing the property 'radius'"), std::string::npos)
      << r.text();
  EXPECT_NE(r.text().find("test.task:2:10: error: material 'm' is missing the property 'density'"), std::string::npos)
      << r.text();
}

TEST(Checker, MisspeltPropertyIsNotAlsoMissing) {
  auto r = check_text("box wall centre (0, 0.62, 1.0) m size (2.0, 0.04, 2.0) m\n");
  EXPECT_EQ(r.count("unknown-property"), 1u) << r.text();
  EXPECT_EQ(r.count("missing-property"), 0u) << r.text();
}

TEST(Checker, RepeatedProperty) {
  auto r = check_text("sphere s center (0, 0, 0) m radius 1 cm radius 2 cm\n");
  EXPECT_DIAG(r, "duplicate-property", "property 'radius' is given twice", 1, 41);
}

TEST(Checker, InstructionOnHandThatDoesNotExist) {
  auto r = scene("task t {\n  grasp hose.handle with op.third_hand\n  release left_foot\n}\n");
  EXPECT_DIAG(r, "unknown-member",
              "manikin 'op' has no hand or foot 'third_hand'; valid members: both_hands, left_foot, left_hand, "
              "right_foot, right_hand",
              15, 29);
  EXPECT_DIAG(r, "type-mismatch", "release expects a hand, found a foot 'left_foot'", 16, 11);
}

TEST(Checker, HandsNeedAManikin) {
  auto r = check_text("task t {\n  release right_hand\n}\n");
  EXPECT_DIAG(r, "no-manikin", "'right_hand' needs a manikin, and none is declared", 2, 11);
}

TEST(Checker, TwoManikinsNeedQualifiedHands) {
  auto r = check_text(
      "import \"manikins\"\n"
      "manikin a = male50 at (0, 0, 0) m\n"
      "manikin b = female50 at (1, 0, 0) m\n"
      "task t {\n  release right_hand\n}\n");
  EXPECT_DIAG(r, "ambiguous-hand", "'right_hand' is ambiguous with 2 manikins; write a.right_hand or b.right_hand", 5,
              11);
  EXPECT_EQ(r.diagnostics->error_count(), 1u) << r.text();  // no release cascade
}

TEST(Checker, ReleaseOfHandNeverGrasped) {
  auto r = scene("task t {\n  grasp hose.handle with right_hand\n  release left_hand\n  release right_hand\n}\n");
  EXPECT_DIAG(r, "release-without-grasp",
              "release of 'left_hand', which has not grasped or supported on anything before", 16, 11);
}

TEST(Checker, ReleaseEndsASupport) {
  // The runtime ends a support with `release`; the checker must accept it (and the hand may then grasp).
  auto ok =
      scene("task t {\n  support left_hand on floor\n  release left_hand\n  grasp hose.handle with left_hand\n}\n");
  EXPECT_EQ(ok.diagnostics->error_count(), 0u) << ok.text();
  auto in_proc = scene(
      "proc lean() {\n  support left_hand on floor\n}\nproc stand() {\n  release left_hand\n}\ntask t {\n  lean()\n  "
      "stand()\n}\n");
  EXPECT_EQ(in_proc.diagnostics->error_count(), 0u) << in_proc.text();
  auto foot = scene("task t {\n  support left_foot on floor\n  release left_hand\n}\n");
  EXPECT_DIAG(foot, "release-without-grasp",
              "release of 'left_hand', which has not grasped or supported on anything before", 16, 11);
}

TEST(Checker, GraspInsideProcCountsForRelease) {
  auto r = scene(
      "proc take(c) {\n  grasp c with left_hand\n}\n"
      "task t {\n  take(c: hose.handle)\n  release left_hand\n}\n");
  EXPECT_CLEAN(r);
}

TEST(Checker, ProcArgumentErrors) {
  auto r = scene(
      "proc clip_in(c, f, push: 50 N) {\n"
      "  move c to f tolerance 10 mm -> 1 mm\n"
      "  snap c into f force push\n"
      "}\n"
      "task t {\n"
      "  grasp hose.handle with right_hand\n"
      "  clip_in(c: hose.handle, f: socket, push: 2 m)\n"
      "  clip_in(c: hose.handle, fixture: socket)\n"
      "  clip_in(c: hose.handle, c: hose.base, f: socket)\n"
      "}\n");
  EXPECT_DIAG(r, "dimension-mismatch",
              "argument 'push' of proc 'clip_in' expects force (N) (the type of its default), found length (m)", 20,
              44);
  EXPECT_DIAG(r, "unknown-argument", "proc 'clip_in' has no parameter 'fixture'", 21, 27);
  EXPECT_EQ(r.count("missing-argument"), 1u) << r.text();
  EXPECT_NE(r.text().find("test.task:21:3: error: call of proc 'clip_in' is missing the argument 'f'"),
            std::string::npos)
      << r.text();
  EXPECT_DIAG(r, "duplicate-argument", "argument 'c' is given twice", 22, 27);
}

TEST(Checker, ProcCallNeedsNamedArguments) {
  auto r = scene("proc p(a) {\n  print a\n}\np(1)\n");
  EXPECT_DIAG(r, "unnamed-argument", "arguments of proc 'p' must be named: p(a: ...)", 17, 3);
  EXPECT_EQ(r.count("missing-argument"), 0u) << r.text();  // no cascade
}

TEST(Checker, TranspositionsAreSuggested) {
  auto r = scene("let v = nrom((1, 2, 3) m)\n");
  EXPECT_DIAG(r, "unknown-name", "unknown name 'nrom'; did you mean 'norm'?", 14, 9);
  EXPECT_EQ(closest_match("splti", {"split", "base"}), "split");
  EXPECT_EQ(closest_match("xyz", {"split", "base"}), "");
}

// A name with a word left out finds the joint that has all its words (before a near spelling);
// two such candidates at the same distance suggest neither.
TEST(Checker, AWordLeftOutIsSuggested) {
  const std::vector<std::string> joints{"right_wrist_flexion", "right_wrist_radial_deviation", "right_elbow_flexion"};
  EXPECT_EQ(closest_match("right_wrist_deviation", joints), "right_wrist_radial_deviation");
  EXPECT_EQ(closest_match("right_wrist_flexon", joints), "right_wrist_flexion");
  EXPECT_EQ(closest_match("right_flexion", joints), "");  // wrist and elbow tie
}

// Joint names are known before the run (the runtime gives the front end the manikin's joints):
// a misspelt one in load(), peak_load() or joint_torque() is a check error, not a run-time one.
TEST(Checker, JointNamesAreCheckedWhenTheFrontEndKnowsThem) {
  const std::vector<std::string> joints{"lumbar_flexion", "right_wrist_flexion", "right_wrist_radial_deviation"};
  const std::string head = "import \"manikins\"\nmanikin op = male50 at (0, 0, 0) m facing +y\n";
  auto r =
      check_text(head + "task t { expect load(\"right_wrist_deviation\") < 1 }\n", testing::small_stdlib(), joints);
  EXPECT_DIAG(r, "unknown-name",
              "'load': unknown joint 'right_wrist_deviation'; did you mean 'right_wrist_radial_deviation'?", 3, 22);
  auto q =
      check_text(head + "task t { expect peak_load(\"op.lumbar_flexon\") < 1 }\n", testing::small_stdlib(), joints);
  EXPECT_DIAG(q, "unknown-name", "'peak_load': unknown joint 'lumbar_flexon'; did you mean 'op.lumbar_flexion'?", 3,
              27);
  auto m = check_text(head + "task t { print joint_torque(\"po.lumbar_flexion\") }\n", testing::small_stdlib(), joints);
  EXPECT_DIAG(m, "unknown-name", "'joint_torque': no manikin 'po' is declared; did you mean 'op.lumbar_flexion'?", 3,
              29);
  auto ok = check_text(head + "task t { expect load(\"op.lumbar_flexion\") + load(\"right_wrist_flexion\") < 1 }\n",
                       testing::small_stdlib(), joints);
  EXPECT_EQ(ok.count("unknown-name"), 0u) << ok.text();
  // Without the joints (a front end on its own) the names wait for the run.
  auto later = check_text(head + "task t { expect load(\"right_wrist_deviation\") < 1 }\n");
  EXPECT_EQ(later.count("unknown-name"), 0u) << later.text();
}

TEST(Checker, OwnNameInItsValue) {
  auto r = check_text("path p = p\nframe f = frame(at: (0, 0, 0) m, upp: +z)\n");
  EXPECT_DIAG(r, "circular-definition", "'p' is used in its own declaration", 1, 10);
  EXPECT_DIAG(r, "unknown-argument", "'frame' has no parameter 'upp'; did you mean 'up'?", 2, 34);
  EXPECT_EQ(r.count("unknown-name"), 0u) << r.text();
}

TEST(Checker, Recursion) {
  auto r = check_text("proc a(n) {\n  b(n: n)\n}\nproc b(n) {\n  a(n: n)\n}\n");
  EXPECT_DIAG(r, "recursion", "recursive call of proc 'a' (a -> b -> a); procs may not call themselves", 5, 3);
  auto self = check_text("proc f() {\n  f()\n}\n");
  EXPECT_DIAG(self, "recursion", "recursive call of proc 'f' (f -> f); procs may not call themselves", 2, 3);
}

TEST(Checker, ProcHasNoValue) {
  auto r = check_text("proc f() {\n  print 1\n}\nlet x = f()\n");
  EXPECT_DIAG(r, "no-value", "proc 'f' does not return a value", 4, 9);
}

TEST(Checker, ApproxToleranceDimension) {
  auto r = scene("task t {\n  expect norm(force(hose.handle)) ~= 163 N within 5 mm\n}\n");
  EXPECT_DIAG(r, "dimension-mismatch", "the tolerance of '~=' must be a percentage or force (N), found length (m)", 15,
              51);
  auto ok = scene("task t {\n  expect norm(force(hose.handle)) ~= 163 N within 2 N\n}\n");
  EXPECT_CLEAN(ok);
}

TEST(Checker, ComparisonDimensions) {
  auto r = scene("task t {\n  expect norm(force(hose.handle)) < 200 m\n}\n");
  EXPECT_DIAG(r, "dimension-mismatch", "cannot compare force (N) and length (m)", 15, 35);
}

TEST(Checker, ConversionDimension) {
  auto r = scene("let a = 3 m in N\nlet b = 3 m in mm\n");
  EXPECT_DIAG(r, "dimension-mismatch", "cannot convert length (m) to N, a unit of force (N)", 14, 16);
  ASSERT_NE(r.program.global("b"), nullptr);
  ASSERT_TRUE(r.program.global("b")->constant.has_value());
  EXPECT_DOUBLE_EQ(r.program.global("b")->constant->number(), 3000.0);
}

TEST(Checker, VectorComponentsShareDimension) {
  auto r = scene("let v = (1 m, 2 N, 0 m)\n");
  EXPECT_DIAG(r, "dimension-mismatch", "the components of a vector must share one dimension: length (m) and force (N)",
              14, 15);
}

TEST(Checker, PowerOfQuantity) {
  auto r = scene("let a = (2 m) ^ 2\nlet b = 2 ^ 0.5\nlet n = 2\nlet c = (2 m) ^ (n + 1)\nlet d = (2 m) ^ 0.5\n");
  EXPECT_DIAG(r, "invalid-exponent", "the exponent of length (m) must be a constant integer", 18, 17);
  ASSERT_NE(r.program.global("c"), nullptr);
  EXPECT_EQ(r.program.global("c")->type.dimension, (Dimension{0, 3, 0, 0}));
  EXPECT_DOUBLE_EQ(r.program.global("c")->constant->number(), 8.0);
}

TEST(Checker, DivisionByConstantZero) {
  auto r = scene("let a = 1 m / 0\n");
  EXPECT_DIAG(r, "division-by-zero", "division by zero", 14, 15);
}

TEST(Checker, UseBeforeDeclaration) {
  auto r = scene("let a = b + 1\nlet b = 2\n");
  EXPECT_DIAG(r, "use-before-declaration", "'b' is used before its declaration at line 15", 14, 9);
}

TEST(Checker, DeclarationsAreHoisted) {
  auto r = check_text(
      "cable c { length 1 m  material late }\n"
      "material late { EI 0.1 N*m^2  GJ 0.1 N*m^2  EA 1e4 N  linear_density 0.2 kg/m }\n");
  EXPECT_CLEAN(r);
}

TEST(Checker, AssignmentKeepsDimension) {
  auto r = scene("let count = 0\ncount = count + 1\ncount = 2 m\nsocket = 3\n");
  EXPECT_DIAG(r, "dimension-mismatch", "cannot assign length (m) to 'count', which holds a dimensionless number", 16,
              9);
  EXPECT_DIAG(r, "not-assignable", "cannot assign to a fixture 'socket'; only a 'let' binding can be assigned", 17, 1);
}

TEST(Checker, ForLoops) {
  auto r = scene(
      "let moduli = [2 MPa, 4 MPa]\n"
      "for E in moduli {\n  let m = rubber(E: E)\n}\n"
      "for d in 0 mm .. 20 mm step 5 mm {\n  print d in mm\n}\n"
      "for i in 1 .. 3 step 0 {\n  print i\n}\n"
      "for k in 1 m .. 3 N {\n  print k\n}\n");
  EXPECT_DIAG(r, "out-of-range", "the step of a range must not be zero", 21, 22);
  EXPECT_DIAG(r, "dimension-mismatch", "the end of the range expects length (m), found force (N)", 24, 17);
}

TEST(Checker, ListElementsShareType) {
  auto r = scene("let l = [1 MPa, 2 m]\n");
  EXPECT_DIAG(r, "dimension-mismatch", "the elements of a list must have one type: pressure (Pa) and length (m)", 14,
              17);
}

TEST(Checker, ConditionsAreBool) {
  auto r = scene("if 3 m {\n  print 1\n}\n");
  EXPECT_DIAG(r, "type-mismatch", "the condition of 'if' expects a bool, found length (m)", 14, 4);
}

TEST(Checker, NotCallable) {
  auto r = scene("let x = socket(1)\n");
  EXPECT_DIAG(r, "not-callable", "a fixture 'socket' cannot be called", 14, 9);
}

// An unknown member of a type with fixed members lists them (a did-you-mean among at most three
// would say less); a type without members says so.
TEST(Checker, UnknownMemberListsTheValidMembers) {
  auto clip = scene("let a = hose.handle.fooo\n");
  EXPECT_DIAG(clip, "unknown-member", "a clip has no member 'fooo'; valid members: at", 14, 21);
  auto f = scene("let f = frame(at: (0, 0, 1) m, dir: +y)\nlet d = f.dirr\n");
  EXPECT_DIAG(f, "unknown-member", "a frame has no member 'dirr'; valid members: at, dir, up", 15, 11);
  auto model = scene("let h = male50.height\n");
  EXPECT_DIAG(model, "unknown-member", "a manikin model has no member 'height'; valid members: stature, mass, sex", 14,
              16);
  auto length = scene("let l = 3 m\nlet x = l.x\n");
  EXPECT_DIAG(length, "unknown-member", "length (m) has no member 'x' (values of this type have no members)", 15, 11);
}

// A cable's unknown clip with no near name lists the cable's clips (and segments).
TEST(Checker, UnknownClipFarFromAnyListsTheClips) {
  auto r = scene("let a = hose.fooo\n");
  EXPECT_DIAG(r, "unknown-clip", "unknown clip 'fooo' in cable 'hose'; its clips: base, handle", 14, 14);
  auto bare = scene("cable w { length 1 m  material taped_bundle }\nlet a = w.tip\n");
  EXPECT_DIAG(bare, "unknown-clip", "unknown clip 'tip' in cable 'w' (it has no clips)", 15, 11);
}

// The listed members are exactly those the checker accepts.
TEST(Checker, EveryListedMemberIsAccepted) {
  auto r = scene(
      "let f = frame(at: (0, 0, 1) m, dir: +y)\n"
      "let p = (1, 2, 3) m\n"
      "print p.x, p.y, p.z, f.at, f.dir, f.up, male50.stature, male50.mass, male50.sex, hose.handle.at\n");
  EXPECT_TRUE(r.all().empty()) << r.text();
}

// A unit right after a number is a unit even when a let, parameter or loop variable has its
// name: that is a warning which says how to write the product.
TEST(Checker, AUnitAfterANumberWinsOverANameAndIsWarnedAbout) {
  auto r = scene("let g = 9.81\nlet w = 2 g\nlet p = 2 * g\nlet t = 2 min\n");
  EXPECT_DIAG(r, "unit-named-like-a-value",
              "'g' after 2 is the unit 'g', not the let 'g' declared at line 14; to multiply by it write 2 * g", 15,
              11);
  ASSERT_NE(r.program.global("w"), nullptr);
  ASSERT_TRUE(r.program.global("w")->constant);
  EXPECT_DOUBLE_EQ(r.program.global("w")->constant->number(), 0.002);  // two grams, in kg
  EXPECT_TRUE(r.program.global("w")->type.dimension == Dimension::of_mass());
  ASSERT_TRUE(r.program.global("p")->constant);
  EXPECT_DOUBLE_EQ(r.program.global("p")->constant->number(), 2 * 9.81);
  EXPECT_EQ(r.diagnostics->error_count(), 0u) << r.text();
  EXPECT_EQ(r.all().size(), 1u) << r.text();  // `2 min` is minutes: a built-in is no script name
  auto param = scene("proc pause(s) {\n  wait 2 s\n}\n");
  EXPECT_DIAG(param, "unit-named-like-a-value",
              "'s' after 2 is the unit 's', not the parameter 's' declared at line 14; to multiply by it write 2 * s",
              15, 10);
  auto loop = scene("for m in [1, 2] {\n  print (1, 0, 0) m\n}\n");
  EXPECT_DIAG(loop, "unit-named-like-a-value",
              "'m' after (x, y, z) is the unit 'm', not the loop variable 'm' declared at line 14; to multiply by it "
              "write (x, y, z) * m",
              15, 19);
}

TEST(Checker, MemberOfVector) {
  auto r = scene("let p = (1, 2, 3) m\nlet y = p.y\nlet w = p.w\n");
  EXPECT_DIAG(r, "unknown-member", "a vector of length (m) has no member 'w'; valid members: x, y, z", 16, 11);
  ASSERT_NE(r.program.global("y"), nullptr);
  EXPECT_DOUBLE_EQ(r.program.global("y")->constant->number(), 2.0);
}

TEST(Checker, ZeroDirection) {
  auto r = check_text("plane p point (0, 0, 0) m normal (0, 0, 0)\n");
  EXPECT_DIAG(r, "invalid-direction", "property 'normal': a direction cannot be the zero vector", 1, 34);
}

TEST(Checker, DirectionMustBeDimensionless) {
  auto r = check_text("fixture f at (0, 0, 1) m dir (0, 1, 0) m\n");
  EXPECT_DIAG(
      r, "dimension-mismatch",
      "property 'dir' expects a direction (an axis such as +x or a dimensionless vector), found a vector of length "
      "(m)",
      1, 30);
}

TEST(Checker, ManikinModelOverridesAndSex) {
  auto r = check_text(
      "import \"manikins\"\n"
      "manikin tall = male50(stature: 1.90 m, mass: 95 kg) at (1, 0, 0) m\n"
      "manikin odd = family(sex: \"other\", stature: 1.7 m, mass: 70 kg) at (2, 0, 0) m\n"
      "manikin bad = male50(height: 2 m) at (3, 0, 0) m\n");
  EXPECT_DIAG(r, "out-of-range", "'sex' must be \"male\" or \"female\"; found \"other\"", 3, 27);
  EXPECT_DIAG(r, "unknown-argument", "'male50' has no parameter 'height'", 4, 22);
}

TEST(Checker, FloorIsASurface) {
  auto r = scene("task t {\n  support left_hand on floor\n  support right_hand on socket\n}\n");
  EXPECT_DIAG(r, "type-mismatch", "support ... on expects a surface or a geometry, found a fixture 'socket'", 16, 25);
}

TEST(Checker, ConstantsAndTypesRecorded) {
  auto r = scene("let E = 8 MPa\nlet l = 24 mm + 1 cm\n");
  EXPECT_CLEAN(r);
  const Symbol* E = r.program.global("E");
  ASSERT_NE(E, nullptr);
  EXPECT_EQ(E->kind, SymbolKind::let);
  EXPECT_EQ(E->type.kind, TypeKind::number);
  EXPECT_EQ(E->type.dimension, Dimension::of_pressure());
  ASSERT_TRUE(E->constant.has_value());
  EXPECT_DOUBLE_EQ(E->constant->number(), 8e6);
  EXPECT_NEAR(r.program.global("l")->constant->number(), 0.034, 1e-15);
  // The cable symbol knows its clips and its length.
  const Symbol* hose = r.program.global("hose");
  ASSERT_NE(hose, nullptr);
  EXPECT_EQ(hose->type.kind, TypeKind::cable);
  ASSERT_TRUE(hose->cable_length.has_value());
  EXPECT_DOUBLE_EQ(*hose->cable_length, 1.6);
  ASSERT_EQ(hose->members.count("handle"), 1u);
  EXPECT_EQ(hose->members.at("handle")->owner, hose);
  EXPECT_DOUBLE_EQ(hose->members.at("handle")->properties.at("at").number(), 1.6);
  EXPECT_EQ(r.program.global("rubber")->material_form, MaterialForm::isotropic);
  // Every expression of the let has an ExprInfo.
  const auto* let = r.program.main()->script->statements.back()->as<ast::Let>();
  ASSERT_NE(let, nullptr);
  const ExprInfo* info = r.program.info(*let->value);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->type.dimension, Dimension::of_length());
  EXPECT_EQ(r.program.symbol_of(let), r.program.global("l"));
}

TEST(Checker, NameReferencesResolveToSymbols) {
  auto r = scene("task t {\n  grasp hose.handle with right_hand\n  release right_hand\n}\n");
  EXPECT_CLEAN(r);
  const auto* task = r.program.main()->script->statements.back()->as<ast::Task>();
  ASSERT_NE(task, nullptr);
  const auto* grasp = task->body.statements[0]->as<ast::Grasp>();
  ASSERT_NE(grasp, nullptr);
  const ExprInfo* clip = r.program.info(*grasp->clip);
  ASSERT_NE(clip, nullptr);
  ASSERT_NE(clip->symbol, nullptr);
  EXPECT_EQ(clip->symbol->name, "handle");
  EXPECT_EQ(clip->symbol->owner, r.program.global("hose"));
  EXPECT_EQ(clip->type.kind, TypeKind::clip);
  const ExprInfo* hand = r.program.info(*grasp->hand);
  ASSERT_NE(hand, nullptr);
  EXPECT_EQ(hand->type.kind, TypeKind::hand);
}

TEST(Checker, ManyErrorsInOneRun) {
  auto r = scene(
      "let a = 1 m + 1 s\n"
      "let b = nope\n"
      "sphere s center (0, 0, 0) m radius -1 m\n"
      "task t {\n  grasp hose.nothing with right_hand\n}\n");
  EXPECT_EQ(r.diagnostics->error_count(), 4u) << r.text();
  // Sorted by position.
  std::uint32_t last = 0;
  for (const auto& d : r.all()) {
    EXPECT_GE(d.range.begin, last);
    last = d.range.begin;
  }
}

TEST(Checker, BuiltinNames) {
  const auto& names = builtin_names();
  for (const char* n : {"norm", "frame", "hollow_circle", "family", "force", "contact_force", "time"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

}  // namespace
}  // namespace marionette::lang
