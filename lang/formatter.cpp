#include "lang/formatter.hpp"

#include <algorithm>
#include <string_view>
#include <unordered_map>

#include "lang/ast_printer.hpp"
#include "lang/parser.hpp"

namespace marionette::lang {

namespace {

using namespace ast;

// Prints a tree back as text. Every token is emitted with (a lower bound of) its source offset,
// so that each comment comes out between the same two tokens as in the source: comments on their
// own line stay on their own line, comments after code stay after it.
class Formatter {
 public:
  Formatter(const Script& script, const SourceFile& file, const std::vector<Comment>& comments)
      : script_(script), file_(file), text_(file.text()), comments_(comments) {}

  std::string run() {
    std::vector<const Declaration*> top;
    for (const auto& s : script_.statements) top.push_back(s->as<Declaration>());
    plan_alignment(top);
    for (const auto& s : script_.statements) statement(*s);
    // Comments after the last statement.
    comments_before(UINT32_MAX);
    end_line();
    return std::move(out_);
  }

 private:
  // ------------------------------------------------------------------------------------------
  // Output

  std::uint32_t line_of(std::uint32_t offset) const { return file_.line_column(offset).line; }

  std::string indentation() const {
    const int levels = indent_ + (in_statement_ && statement_has_output_ && !closer_line_ ? 2 : 0);
    return std::string(static_cast<std::size_t>(levels) * 2, ' ');
  }

  void end_line() {
    if (line_.empty()) return;
    out_ += line_;
    out_ += '\n';
    line_.clear();
    space_ = false;
  }

  void blank_line_if_source_had_one(std::uint32_t line) {
    if (!at_block_start_ && last_line_ != 0 && line > last_line_ + 1) out_ += '\n';
  }

  // Only spaces, tabs and ';' between `from` and `to` in the source.
  bool nothing_but_space_between(std::uint32_t from, std::uint32_t to) const {
    if (from > to || to > text_.size()) return false;
    for (std::uint32_t i = from; i < to; ++i) {
      const char c = text_[i];
      if (c != ' ' && c != '\t' && c != ';' && c != '\r') return false;
    }
    return true;
  }

  // Emits the comments that begin before `offset`.
  void comments_before(std::uint32_t offset) {
    const auto& comments = comments_;
    while (next_comment_ < comments.size() && comments[next_comment_].range.begin < offset) {
      const Comment& c = comments[next_comment_++];
      const std::uint32_t cl = line_of(c.range.begin);
      if (!line_.empty()) {
        if (cl == last_line_) {
          line_ += "  ";
          line_ += c.text;
          end_line();
          last_line_ = cl;
          continue;
        }
        end_line();
      }
      blank_line_if_source_had_one(cl);
      out_ += indentation();
      out_ += c.text;
      out_ += '\n';
      last_line_ = cl;
      at_block_start_ = false;
    }
  }

  // Appends one token (or a run of tokens printed as one) that starts at `offset` in the source.
  void put(std::string_view text, std::uint32_t offset) {
    comments_before(offset);
    if (line_.empty()) {
      line_ = indentation();
      closer_line_ = false;
    } else if (space_) {
      line_ += ' ';
    }
    space_ = false;
    line_ += text;
    last_line_ = line_of(offset);
    statement_has_output_ = true;
    at_block_start_ = false;
  }

  void space() { space_ = true; }

  // Ends the line of an item (statement, property) whose last token ends at `end`, taking a comment
  // that follows on the same source line with it.
  void end_item(std::uint32_t end) {
    const auto& comments = comments_;
    if (next_comment_ < comments.size()) {
      const Comment& c = comments[next_comment_];
      if (line_of(c.range.begin) == last_line_ && nothing_but_space_between(end, c.range.begin)) {
        ++next_comment_;
        if (finishing_) {
          const auto it = align_.find(finishing_);
          if (it != align_.end() && it->second.comment) {
            const std::size_t target = static_cast<std::size_t>(indent_) * 2 + it->second.comment;
            if (line_.size() < target) line_.append(target - line_.size(), ' ');
          }
        }
        line_ += "  ";
        line_ += c.text;
      }
    }
    end_line();
  }

  // Starts a new item (statement, property, nested declaration) beginning at `begin`.
  void begin_item(std::uint32_t begin) {
    comments_before(begin);
    end_line();
    blank_line_if_source_had_one(line_of(begin));
    in_statement_ = true;
    statement_has_output_ = false;
  }

  void finish_item(std::uint32_t end) {
    end_item(end);
    in_statement_ = false;
    statement_has_output_ = false;
  }

  // The offset of `c` at or after `from`, skipping white space, line breaks, commas and comments;
  // `fallback` when something else comes first.
  std::uint32_t find_after(std::uint32_t from, char c, std::uint32_t fallback) const {
    std::size_t i = from;
    while (i < text_.size()) {
      const char ch = text_[i];
      if (ch == c) return static_cast<std::uint32_t>(i);
      if (ch == '#') {
        while (i < text_.size() && text_[i] != '\n') ++i;
        continue;
      }
      if (ch != ' ' && ch != '\t' && ch != '\r' && ch != '\n' && ch != ',') break;
      ++i;
    }
    return fallback;
  }

  // ------------------------------------------------------------------------------------------
  // Blocks

  // `{` ... `}` of a statement block. The `{` goes on the current line.
  void block(const Block& b) {
    const std::uint32_t open = b.range.begin;
    const std::uint32_t close = b.range.end > b.range.begin ? b.range.end - 1 : b.range.begin;
    space();
    if (b.statements.empty() && !has_comment_in(open, close)) {
      put("{}", open);
      return;
    }
    put("{", open);
    open_block(open);
    for (const auto& s : b.statements) statement(*s);
    close_block(close);
  }

  bool has_comment_in(std::uint32_t from, std::uint32_t to) const {
    const auto& comments = comments_;
    return next_comment_ < comments.size() && comments[next_comment_].range.begin > from &&
           comments[next_comment_].range.begin < to;
  }

  void open_block(std::uint32_t brace) {
    const bool was_in_statement = in_statement_;
    saved_.push_back({was_in_statement, statement_has_output_});
    end_item(brace + 1);
    ++indent_;
    in_statement_ = false;
    statement_has_output_ = false;
    at_block_start_ = true;
  }

  void close_block(std::uint32_t brace) {
    // Comments before the '}' stay inside the block; no blank line before the '}'.
    comments_before(brace);
    end_line();
    --indent_;
    const auto s = saved_.back();
    saved_.pop_back();
    in_statement_ = s.first;
    statement_has_output_ = false;
    put("}", brace);
    statement_has_output_ = s.second;
  }

  // ------------------------------------------------------------------------------------------
  // Units and expressions

  void unit(const UnitExpr& u, bool after_value) {
    const std::string t = unit_text(u);
    if (after_value && !(u.factors.size() == 1 && u.factors[0].name == "%")) space();
    put(t, u.range.begin);
  }

  void expr(const Expr& e) {
    visit(e, overloaded{
                 [&](const NumberLiteral& n) {
                   put(n.text, n.range.begin);
                   if (n.unit) unit(*n.unit, true);
                 },
                 [&](const StringLiteral& s) { put(string_literal_text(s.value), s.range.begin); },
                 [&](const BoolLiteral& b) { put(b.value ? "true" : "false", b.range.begin); },
                 [&](const Name& n) { put(n.id.name, n.range.begin); },
                 [&](const AxisLiteral& a) {
                   std::string t(1, a.sign < 0 ? '-' : '+');
                   t += a.axis;
                   put(t, a.range.begin);
                 },
                 [&](const VectorLiteral& v) {
                   open_bracket("(", v.range.begin, v.components[0]->range.begin);
                   for (std::size_t i = 0; i < 3; ++i) {
                     if (i > 0) comma_between(v.components[i - 1]->range.end, v.components[i]->range.begin);
                     expr(*v.components[i]);
                   }
                   const std::uint32_t last_end = v.components[2]->range.end;
                   close_bracket(")", last_end, find_after(last_end, ')', last_end), true);
                   if (v.unit) unit(*v.unit, true);
                 },
                 [&](const ListLiteral& l) {
                   open_bracket("[", l.range.begin, l.elements.empty() ? l.range.end - 1 : l.elements[0]->range.begin);
                   separated(l.elements);
                   if (l.elements.empty()) {
                     put("]", l.range.end - 1);
                   } else {
                     close_bracket("]", l.elements.back()->range.end, l.range.end - 1, true);
                   }
                 },
                 [&](const Group& g) {
                   open_bracket("(", g.range.begin, g.inner->range.begin);
                   expr(*g.inner);
                   close_bracket(")", g.inner->range.end, g.range.end - 1, false);
                 },
                 [&](const Call& c) {
                   expr(*c.callee);
                   open_bracket("(", c.open_paren.begin, c.args.empty() ? c.range.end - 1 : c.args[0].range.begin);
                   for (std::size_t i = 0; i < c.args.size(); ++i) {
                     if (i > 0) comma_between(c.args[i - 1].range.end, c.args[i].range.begin);
                     const Argument& a = c.args[i];
                     if (a.name) {
                       put(a.name->name, a.name->range.begin);
                       put(":", a.name->range.end);
                       space();
                     }
                     expr(*a.value);
                   }
                   if (c.args.empty()) {
                     put(")", c.range.end - 1);
                   } else {
                     close_bracket(")", c.args.back().range.end, c.range.end - 1, true);
                   }
                 },
                 [&](const Member& m) {
                   expr(*m.object);
                   put(".", m.object->range.end);
                   put(m.member.name, m.member.range.begin);
                 },
                 [&](const Index& i) {
                   expr(*i.object);
                   open_bracket("[", i.object->range.end, i.index->range.begin);
                   expr(*i.index);
                   close_bracket("]", i.index->range.end, i.range.end - 1, false);
                 },
                 [&](const Unary& u) {
                   put(unary_op_text(u.op), u.op_range.begin);
                   if (u.op == UnaryOp::logical_not) space();
                   expr(*u.operand);
                 },
                 [&](const Binary& b) {
                   expr(*b.lhs);
                   const bool tight = b.op == BinaryOp::power;  // x^2
                   if (!tight) space();
                   put(binary_op_text(b.op), b.op_range.begin);
                   if (!tight) space();
                   expr(*b.rhs);
                 },
                 [&](const Convert& c) {
                   expr(*c.value);
                   space();
                   put("in", c.value->range.end);
                   unit(c.unit, true);
                 },
             });
  }

  // A line break the source has between `from` and `to` (inside brackets) is kept.
  bool source_breaks(std::uint32_t from, std::uint32_t to) const { return from < to && line_of(from) < line_of(to); }

  void comma_between(std::uint32_t prev_end, std::uint32_t next_begin) {
    const std::uint32_t comma = find_after(prev_end, ',', prev_end);
    put(",", comma);
    if (source_breaks(comma, next_begin)) {
      comments_before(next_begin);
      end_line();
    } else {
      space();
    }
  }

  void open_bracket(std::string_view text, std::uint32_t offset, std::uint32_t first_begin) {
    put(text, offset);
    if (source_breaks(offset, first_begin)) {
      comments_before(first_begin);
      end_line();
    }
  }

  // A closing bracket on a line of its own in the source stays so (at the statement's
  // indentation, after a trailing comma where one is allowed).
  void close_bracket(std::string_view text, std::uint32_t last_end, std::uint32_t offset, bool trailing_comma) {
    if (source_breaks(last_end, offset)) {
      if (trailing_comma) put(",", last_end);
      comments_before(offset);
      end_line();
      closer_line_ = true;
    }
    put(text, offset);
  }

  void separated(const std::vector<ExprPtr>& items) {
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i > 0) comma_between(items[i - 1]->range.end, items[i]->range.begin);
      expr(*items[i]);
    }
  }

  // The options of `grasp` in source order (`via` by its first point).
  void grasp_options(const Grasp& g) {
    std::vector<const Expr*> options;
    const Expr* via = g.via.empty() ? nullptr : g.via.front().get();
    for (const Expr* o : std::initializer_list<const Expr*>{g.offset.get(), g.free_about.get(), via})
      if (o) options.push_back(o);
    std::sort(options.begin(), options.end(),
              [](const Expr* a, const Expr* c) { return a->range.begin < c->range.begin; });
    for (const Expr* o : options) {
      if (o == via) {
        word("via", o->range.begin);
        separated(g.via);
        continue;
      }
      word(o == g.offset.get() ? "offset" : "free about", o->range.begin);
      expr(*o);
    }
  }

  // `via P, Q` of `move ... to`: before its other options (`before`) when it comes before the first
  // of them (at `first`) in the source, else after them.
  void via_points(const std::vector<ExprPtr>& via, bool before, std::uint32_t first) {
    if (via.empty() || before != (via.front()->range.begin < first)) return;
    word("via", via.front()->range.begin);
    separated(via);
  }

  // A keyword in the middle of a statement: one space either side.
  void word(std::string_view w, std::uint32_t offset) {
    space();
    put(w, offset);
    space();
  }

  // ------------------------------------------------------------------------------------------
  // Statements

  // Runs of consecutive one-line declarations of one kind (no blank line between them, no block,
  // no comment inside; comment lines between them are fine) are printed as a table: the names
  // padded to one width, and the first header property too when it has the same name on every
  // line (padded only where something follows it).
  void plan_alignment(const std::vector<const Declaration*>& items) {
    std::size_t i = 0;
    while (i < items.size()) {
      std::size_t j = i;
      while (j < items.size() && alignable(items[j]) &&
             (j == i || (items[j]->decl_kind == items[i]->decl_kind && adjacent(*items[j - 1], *items[j])))) {
        ++j;
      }
      if (j - i >= 2) align_run(items, i, j);
      i = j == i ? i + 1 : j;
    }
  }

  bool alignable(const Declaration* d) const {
    if (!d || d->block) return false;
    // No comment inside (it would break the line).
    const auto it = std::lower_bound(comments_.begin(), comments_.end(), d->range.begin,
                                     [](const Comment& c, std::uint32_t at) { return c.range.begin < at; });
    return it == comments_.end() || it->range.begin >= d->range.end;
  }

  // No blank line between `a` and `b`: every line between them holds a comment.
  bool adjacent(const Declaration& a, const Declaration& b) const {
    const std::uint32_t a_line = line_of(a.range.end);
    const std::uint32_t b_line = line_of(b.range.begin);
    if (b_line <= a_line) return false;
    std::uint32_t comment_lines = 0;
    auto it = std::lower_bound(comments_.begin(), comments_.end(), a.range.end,
                               [](const Comment& c, std::uint32_t at) { return c.range.begin < at; });
    for (; it != comments_.end() && it->range.begin < b.range.begin; ++it) {
      if (line_of(it->range.begin) != a_line) ++comment_lines;
    }
    return comment_lines == b_line - a_line - 1;
  }

  // The comment after `d` on its last line, if any.
  const Comment* trailing_comment(const Declaration& d) const {
    const auto it = std::lower_bound(comments_.begin(), comments_.end(), d.range.end,
                                     [](const Comment& c, std::uint32_t at) { return c.range.begin < at; });
    if (it == comments_.end() || line_of(it->range.begin) != line_of(d.range.end)) return nullptr;
    return nothing_but_space_between(d.range.end, it->range.begin) ? &*it : nullptr;
  }

  static const Property* first_header_property(const Declaration& d) {
    for (const auto& p : d.properties) {
      if (!p.in_block) return &p;
    }
    return nullptr;
  }

  static std::size_t header_property_count(const Declaration& d) {
    return static_cast<std::size_t>(
        std::count_if(d.properties.begin(), d.properties.end(), [](const Property& p) { return !p.in_block; }));
  }

  void align_run(const std::vector<const Declaration*>& items, std::size_t begin, std::size_t end) {
    std::size_t name_width = 0;
    for (std::size_t k = begin; k < end; ++k) {
      name_width = std::max(name_width, items[k]->name.name.size());
    }
    // The first property column: same name everywhere, no `= EXPR`.
    const Property* first = first_header_property(*items[begin]);
    bool columns = first != nullptr;
    for (std::size_t k = begin; k < end && columns; ++k) {
      const Property* p = first_header_property(*items[k]);
      columns = !items[k]->init && p && p->name.name == first->name.name;
    }
    std::size_t property_width = 0;
    if (columns) {
      static const std::vector<Comment> no_comments;
      for (std::size_t k = begin; k < end; ++k) {
        Formatter scratch(script_, file_, no_comments);
        scratch.property(*first_header_property(*items[k]));
        property_width = std::max(property_width, scratch.line_.size());
      }
    }
    for (std::size_t k = begin; k < end; ++k) {
      Align a;
      const bool something_follows = items[k]->init || header_property_count(*items[k]) > 0;
      if (something_follows) a.name = name_width;
      if (columns && header_property_count(*items[k]) > 1) a.property = property_width;
      align_[items[k]] = a;
    }
    // Trailing comments of the run start in one column.
    std::size_t code_width = 0;
    std::vector<bool> commented(end - begin, false);
    for (std::size_t k = begin; k < end; ++k) {
      commented[k - begin] = trailing_comment(*items[k]) != nullptr;
      if (!commented[k - begin]) continue;
      static const std::vector<Comment> no_comments;
      Formatter scratch(script_, file_, no_comments);
      scratch.align_ = align_;
      scratch.declaration(*items[k]);
      code_width = std::max(code_width, scratch.line_.size());
    }
    for (std::size_t k = begin; k < end; ++k) {
      if (commented[k - begin]) align_[items[k]].comment = code_width;
    }
  }

  void property(const Property& p) {
    put(p.name.name, p.name.range.begin);
    for (std::size_t i = 0; i < p.values.size(); ++i) {
      if (i > 0) {
        comma_between(p.values[i - 1]->range.end, p.values[i]->range.begin);
      } else {
        space();
      }
      expr(*p.values[i]);
    }
  }

  void pad_to(std::size_t start, std::size_t width) {
    const std::size_t written = line_.size() - start;
    if (written < width) line_.append(width - written, ' ');
  }

  void declaration(const Declaration& d) {
    const auto it = align_.find(&d);
    const Align a = it == align_.end() ? Align{} : it->second;
    put(decl_kind_name(d.decl_kind), d.range.begin);
    space();
    std::size_t start = line_.size() + 1;
    put(d.name.name, d.name.range.begin);
    if (a.name) pad_to(start, a.name);
    if (d.init) {
      word("=", d.name.range.end);
      expr(*d.init);
    }
    bool first = true;
    for (const auto& p : d.properties) {
      if (p.in_block) continue;
      space();
      start = line_.size() + 1;
      property(p);
      if (first && a.property) pad_to(start, a.property);
      first = false;
    }
    if (!d.block) return;
    const std::uint32_t open = d.block->begin;
    const std::uint32_t close = d.block->end > d.block->begin ? d.block->end - 1 : d.block->begin;
    std::vector<const Property*> inner;
    for (const auto& p : d.properties) {
      if (p.in_block) inner.push_back(&p);
    }
    space();
    if (inner.empty() && d.nested.empty() && !has_comment_in(open, close)) {
      put("{}", open);
      return;
    }
    put("{", open);
    open_block(open);
    {
      std::vector<const Declaration*> items;
      std::size_t pi = 0, ni = 0;
      while (pi < inner.size() || ni < d.nested.size()) {
        const bool take_property =
            ni >= d.nested.size() || (pi < inner.size() && inner[pi]->range.begin < d.nested[ni]->range.begin);
        if (take_property) {
          ++pi;
          items.push_back(nullptr);
        } else {
          items.push_back(d.nested[ni++].get());
        }
      }
      plan_alignment(items);
    }
    std::size_t pi = 0, ni = 0;
    while (pi < inner.size() || ni < d.nested.size()) {
      const bool take_property =
          ni >= d.nested.size() || (pi < inner.size() && inner[pi]->range.begin < d.nested[ni]->range.begin);
      if (take_property) {
        const Property& p = *inner[pi++];
        begin_item(p.range.begin);
        property(p);
        finish_item(p.range.end);
      } else {
        const Declaration& n = *d.nested[ni++];
        begin_item(n.range.begin);
        declaration(n);
        finishing_ = &n;
        finish_item(n.range.end);
        finishing_ = nullptr;
      }
    }
    close_block(close);
  }

  void statement(const Stmt& s) {
    begin_item(s.range.begin);
    const std::uint32_t b = s.range.begin;
    visit(s, [&](const auto& node) { print(node, b); });
    finishing_ = s.as<Declaration>();
    finish_item(s.range.end);
    finishing_ = nullptr;
  }

  void print(const Import& i, std::uint32_t b) {
    put("import", b);
    space();
    put(string_literal_text(i.path), i.path_range.begin);
  }

  void print(const Declaration& d, std::uint32_t) { declaration(d); }

  void print(const Task& t, std::uint32_t b) {
    put("task", b);
    space();
    put(t.name.name, t.name.range.begin);
    block(t.body);
  }

  void print(const Proc& p, std::uint32_t b) {
    put("proc", b);
    space();
    put(p.name.name, p.name.range.begin);
    const std::uint32_t open = find_after(p.name.range.end, '(', p.name.range.end);
    const std::uint32_t after = p.params.empty() ? open + 1 : p.params.back().range.end;
    const std::uint32_t close = find_after(after, ')', after);
    open_bracket("(", open, p.params.empty() ? close : p.params[0].range.begin);
    for (std::size_t i = 0; i < p.params.size(); ++i) {
      if (i > 0) comma_between(p.params[i - 1].range.end, p.params[i].range.begin);
      const Param& param = p.params[i];
      put(param.name.name, param.name.range.begin);
      if (param.default_value) {
        put(":", param.name.range.end);
        space();
        expr(*param.default_value);
      }
    }
    if (p.params.empty()) {
      put(")", close);
    } else {
      close_bracket(")", after, close, true);
    }
    block(p.body);
  }

  void print(const Let& l, std::uint32_t b) {
    put("let", b);
    space();
    put(l.name.name, l.name.range.begin);
    word("=", l.name.range.end);
    expr(*l.value);
  }

  void print(const Assign& a, std::uint32_t) {
    put(a.target.name, a.target.range.begin);
    word("=", a.target.range.end);
    expr(*a.value);
  }

  void print(const For& f, std::uint32_t b) {
    put("for", b);
    space();
    put(f.variable.name, f.variable.range.begin);
    word("in", f.variable.range.end);
    expr(*f.source);
    if (f.range_end) {
      word("..", f.source->range.end);
      expr(*f.range_end);
      if (f.step) {
        word("step", f.range_end->range.end);
        expr(*f.step);
      }
    }
    block(f.body);
  }

  void print(const If& i, std::uint32_t b) {
    for (std::size_t k = 0; k < i.branches.size(); ++k) {
      const IfBranch& br = i.branches[k];
      if (k == 0) {
        put("if", b);
      } else {
        space();
        put("else", br.range.begin);
        space();
        put("if", br.range.begin);
      }
      space();
      expr(*br.condition);
      block(br.body);
    }
    if (i.else_block) {
      space();
      put("else", i.branches.back().range.end);
      block(*i.else_block);
    }
  }

  void print(const Print& p, std::uint32_t b) {
    put("print", b);
    space();
    separated(p.values);
  }

  void print(const Expect& e, std::uint32_t b) {
    put("expect", b);
    space();
    expr(*e.value);
    if (e.is_approx()) {
      word("~=", e.approx_range.begin);
      expr(*e.expected);
      word("within", e.expected->range.end);
      expr(*e.tolerance);
    }
  }

  void print(const CallStmt& c, std::uint32_t) { expr(*c.call); }

  void print(const Grasp& g, std::uint32_t b) {
    put("grasp", b);
    space();
    expr(*g.clip);
    word("with", g.clip->range.end);
    expr(*g.hand);
    // Options in source order (`via` by its first point).
    grasp_options(g);
  }

  void print(const Release& r, std::uint32_t b) {
    put("release", b);
    space();
    expr(*r.hand);
  }

  void print(const Move& m, std::uint32_t b) {
    put("move", b);
    space();
    expr(*m.clip);
    word(m.mode == MoveMode::along ? "along" : "to", m.clip->range.end);
    expr(*m.target);
    const bool steps_first = m.steps && m.tolerance_from && m.steps->range.begin < m.tolerance_from->range.begin;
    auto tolerance = [&] {
      if (!m.tolerance_from) return;
      word("tolerance", m.tolerance_from->range.begin);
      expr(*m.tolerance_from);
      word("->", m.tolerance_from->range.end);
      expr(*m.tolerance_to);
    };
    auto steps = [&] {
      if (!m.steps) return;
      word("steps", m.steps->range.begin);
      expr(*m.steps);
    };
    const std::uint32_t first = steps_first        ? m.steps->range.begin
                                : m.tolerance_from ? m.tolerance_from->range.begin
                                : m.steps          ? m.steps->range.begin
                                                   : UINT32_MAX;
    via_points(m.via, true, first);
    if (steps_first) {
      steps();
      tolerance();
    } else {
      tolerance();
      steps();
    }
    via_points(m.via, false, first);
  }

  void print(const Support& s, std::uint32_t b) {
    put("support", b);
    space();
    expr(*s.hand);
    word("on", s.hand->range.end);
    expr(*s.surface);
    if (s.at) {
      word("at", s.surface->range.end);
      expr(*s.at);
    }
  }

  void print(const Snap& s, std::uint32_t b) {
    put("snap", b);
    space();
    expr(*s.clip);
    word("into", s.clip->range.end);
    expr(*s.fixture);
    word("force", s.fixture->range.end);
    expr(*s.force);
    if (s.over) {
      word("over", s.force->range.end);
      expr(*s.over);
    }
  }

  void print(const Look& l, std::uint32_t b) {
    put("look", b);
    word("at", b);
    expr(*l.target);
  }

  void print(const Wait& w, std::uint32_t b) {
    put("wait", b);
    space();
    expr(*w.duration);
  }

  void print(const Feedback& f, std::uint32_t b) {
    put("feedback", b);
    space();
    put(f.on ? "on" : "off", f.word_range.begin);
  }

  void print(const Feet& f, std::uint32_t b) {
    put("feet", b);
    space();
    put(f.mode == FeetMode::fixed ? "fixed" : "sliding", f.word_range.begin);
  }

  void print(const Reset&, std::uint32_t b) { put("reset", b); }

  const Script& script_;
  // Column widths of declarations aligned with their neighbours (see plan_alignment).
  struct Align {
    std::size_t name = 0;      // pad the name to this width (0: no padding)
    std::size_t property = 0;  // pad the first property to this width (0: no padding)
    std::size_t comment = 0;   // pad the code before a trailing comment to this width (0: none)
  };
  std::unordered_map<const Declaration*, Align> align_;
  const SourceFile& file_;
  std::string_view text_;
  const std::vector<Comment>& comments_;
  std::string out_;
  std::string line_;
  bool space_ = false;
  int indent_ = 0;
  bool in_statement_ = false;
  bool statement_has_output_ = false;
  bool at_block_start_ = true;
  bool closer_line_ = false;                // the current line starts with a closing bracket
  const Declaration* finishing_ = nullptr;  // the declaration whose line is being ended
  std::uint32_t last_line_ = 0;
  std::size_t next_comment_ = 0;
  std::vector<std::pair<bool, bool>> saved_;
};

bool same_comments(const Script& a, const Script& b) {
  if (a.comments.size() != b.comments.size()) return false;
  for (std::size_t i = 0; i < a.comments.size(); ++i) {
    if (a.comments[i].text != b.comments[i].text) return false;
  }
  return true;
}

}  // namespace

std::string format_script(const ast::Script& script, const SourceFile& file) {
  return Formatter(script, file, script.comments).run();
}

std::string format_source(const SourceFile& file, DiagnosticEngine& diagnostics) {
  const std::size_t errors_before = diagnostics.error_count();
  const auto script = parse(file, diagnostics);
  if (diagnostics.error_count() > errors_before) return file.text();
  std::string formatted = format_script(*script, file);
  // Safety net: the canonical text must parse back to the same tree with the same comments.
  SourceManager scratch_sources;
  DiagnosticEngine scratch(scratch_sources);
  const SourceFile again(file.id(), file.path(), formatted);
  const auto reparsed = parse(again, scratch);
  if (scratch.has_errors() || !structurally_equal(*script, *reparsed) || !same_comments(*script, *reparsed)) {
    diagnostics.error("formatter-internal", SourceRange{file.id(), 0, 0},
                      "internal error in the formatter: its output does not parse back to the same script; the "
                      "file is left unchanged (please report this)");
    return file.text();
  }
  return formatted;
}

}  // namespace marionette::lang
