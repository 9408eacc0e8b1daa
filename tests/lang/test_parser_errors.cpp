// Parser: error messages with exact positions, recovery, nesting limits, robustness against
// garbage; helpers in parser_test_util.hpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <string>

#include "lang/ast.hpp"
#include "lang/ast_printer.hpp"
#include "lang/diagnostics.hpp"
#include "lang/parser.hpp"
#include "lang/source.hpp"
#include "tests/lang/parser_test_util.hpp"

namespace marionette::lang {
namespace {

using namespace parser_testing;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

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
  EXPECT_THAT(errs("scene cell frcition 0.4"),
              ElementsAre("1:12 unknown-property: unknown property 'frcition' for scene; did you mean 'friction'?"));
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
  EXPECT_THAT(
      errs("task t {\n  scene cell friction 0.4\n}"),
      ElementsAre("2:3 misplaced-statement: declarations are only allowed at the top level of a file, not inside "
                  "a block ('scene')"));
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
  // What could be parsed is in the tree: the manikin cut short by its error is kept with what was
  // read before it (its name stays declared), marked incomplete, as is the cable whose section line
  // failed; the clip after that line is whole.
  EXPECT_EQ(
      to_sexpr(*p->script),
      "(import \"manikins\")\n"
      "(decl manikin op (= male50) (at (vec (num 0) (- (num 0.55)) (num 0) m)) (facing +y))\n"
      "(decl cable hose (block (decl clip base (at (num 0 m)) (fixed) (pose (vec (num 0.45) (num 0.10) (num 0.95) m)) "
      "(dir -x))))\n"
      "(task connect (block (move-along (. hose base) p (tolerance (num 30 mm) (num 1 mm))) (wait (num 2 s)) "
      "(print \"done\")))\n"
      "(let x <error>)\n");
  const auto* manikin = p->script->statements.at(1)->as<ast::Declaration>();
  const auto* cable = p->script->statements.at(2)->as<ast::Declaration>();
  ASSERT_TRUE(manikin && cable);
  EXPECT_TRUE(manikin->incomplete);
  EXPECT_TRUE(cable->incomplete);
  EXPECT_FALSE(cable->nested.at(0)->incomplete);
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
