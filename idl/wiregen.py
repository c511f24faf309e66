#!/usr/bin/env python3
"""Generates Sintonia's project-owned wire structs and the per-vendor field mappings from the IDL.

The IDL is the one definition of the wire. From it this script writes, into the build tree:
  types.h           sintonia::wire structs and enums (std types only), visit_fields, TypeInfo
  fast_decls.inc, fast_fields.inc
                    one convert() pair per struct between wire:: and fastddsgen's ::sintonia:: classes
  cyclone_decls.inc, cyclone_fields.inc
                    the same for idlc's sintonia_* C structs
The conversion of each field kind (string, enum, sequence, nested struct) is written once, by hand, in
the transport backends; the generated code only lists the fields.

It accepts only the IDL subset that both fastddsgen 2.3 and idlc 0.10 handle the same way, and fails
with file:line and the rule broken otherwise (idl/README.md lists the rules).

usage: wiregen.py <file.idl> <out_dir>
"""
import re
import sys
from dataclasses import dataclass, field

PRIMITIVES = {
    "boolean": "bool",
    "octet": "std::uint8_t",
    "short": "std::int16_t",
    "unsigned short": "std::uint16_t",
    "long": "std::int32_t",
    "unsigned long": "std::uint32_t",
    "long long": "std::int64_t",
    "unsigned long long": "std::uint64_t",
    "float": "float",
    "double": "double",
    "string": "std::string",
}
CXX_KEYWORDS = set("""alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t
char16_t char32_t class compl concept const consteval constexpr constinit const_cast continue co_await
co_return co_yield decltype default delete do double dynamic_cast else enum explicit export extern false
float for friend goto if inline int long mutable namespace new noexcept not not_eq nullptr operator or
or_eq private protected public register reinterpret_cast requires return short signed sizeof static
static_assert static_cast struct switch template this thread_local throw true try typedef typeid typename
union unsigned using virtual void volatile wchar_t while xor xor_eq""".split())


class IdlError(Exception):
    pass


@dataclass
class Member:
    name: str
    type: str          # IDL type name of the element (primitive or declared)
    sequence: bool
    key: bool
    line: int


@dataclass
class Struct:
    name: str
    members: list = field(default_factory=list)


@dataclass
class Enum:
    name: str
    values: list


def tokenize(text):
    text = re.sub(r"//[^\n]*", lambda m: " " * len(m.group()), text)
    text = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group()), text, flags=re.S)
    tokens = []
    for lineno, line in enumerate(text.split("\n"), 1):
        for tok in re.findall(r"@?[A-Za-z_][A-Za-z0-9_]*|::|[{}<>;,]|\S", line):
            tokens.append((tok, lineno))
    return tokens


class Parser:
    def __init__(self, path):
        self.path = path
        self.toks = tokenize(open(path, encoding="utf-8").read())
        self.i = 0
        self.module = None
        self.enums = []
        self.structs = []
        self.names = {}

    def fail(self, msg, line=None):
        line = line if line is not None else (self.toks[self.i][1] if self.i < len(self.toks) else "EOF")
        raise IdlError(f"{self.path}:{line}: {msg}")

    def peek(self):
        return self.toks[self.i][0] if self.i < len(self.toks) else None

    def take(self, expected=None):
        if self.i >= len(self.toks):
            self.fail(f"unexpected end of file, expected '{expected}'")
        tok, line = self.toks[self.i]
        if expected is not None and tok != expected:
            self.fail(f"expected '{expected}', found '{tok}'")
        self.i += 1
        return tok

    def declare(self, name, kind):
        low = name.lower()
        if low in self.names:
            self.fail(f"{kind} '{name}' clashes with '{self.names[low]}' (IDL names ignore case)")
        self.names[low] = name

    def parse(self):
        self.take("module")
        self.module = self.take()
        self.take("{")
        while self.peek() != "}":
            annotations = []
            while self.peek() and self.peek().startswith("@"):
                annotations.append(self.take())
            tok = self.peek()
            if tok == "enum":
                if annotations:
                    self.fail("annotations on enums are not in the supported subset")
                self.parse_enum()
            elif tok == "struct":
                if annotations != ["@final"]:
                    self.fail("every struct must be @final (XCDR1): @appendable/@mutable break Fast<->Cyclone matching")
                self.parse_struct()
            else:
                self.fail(f"'{tok}' is outside the supported subset (only enum and @final struct)")
        self.take("}")
        self.take(";")
        if self.peek() is not None:
            self.fail("only one module per file is supported")
        self.check_member_names()

    def parse_enum(self):
        self.take("enum")
        name = self.take()
        self.declare(name, "enum")
        self.take("{")
        values = []
        while True:
            v = self.take()
            if not re.fullmatch(r"[A-Z][A-Z0-9_]*", v):
                self.fail(f"enumerator '{v}' must be UPPER_CASE")
            self.declare(v, "enumerator")
            values.append(v)
            if self.peek() == ",":
                self.take(",")
                continue
            break
        self.take("}")
        self.take(";")
        self.enums.append(Enum(name, values))

    def parse_type(self):
        tok = self.take()
        if tok == "unsigned":
            nxt = self.take()
            if nxt == "long" and self.peek() == "long":
                self.take()
                return "unsigned long long"
            return "unsigned " + nxt
        if tok == "long" and self.peek() == "long":
            self.take()
            return "long long"
        if tok == "sequence":
            self.fail("nested sequences are not supported")
        return tok

    def parse_struct(self):
        self.take("struct")
        name = self.take()
        self.declare(name, "struct")
        s = Struct(name)
        self.take("{")
        while self.peek() != "}":
            key = False
            while self.peek() and self.peek().startswith("@"):
                ann = self.take()
                if ann != "@key":
                    self.fail(f"member annotation '{ann}' is not supported (fastddsgen ignores @optional)")
                key = True
            line = self.toks[self.i][1]
            if self.peek() == "sequence":
                self.take("sequence")
                self.take("<")
                elem = self.parse_type()
                if self.peek() == ",":
                    self.fail("bounded sequences are not in the supported subset")
                self.take(">")
                seq = True
            else:
                elem = self.parse_type()
                if self.peek() == "<":
                    self.fail("bounded strings are not in the supported subset")
                seq = False
            mname = self.take()
            if self.peek() == "[":
                self.fail("arrays are not in the supported subset")
            self.take(";")
            if elem not in PRIMITIVES and elem not in {e.name for e in self.enums} | {t.name for t in self.structs}:
                self.fail(f"member '{mname}': unknown or not yet declared type '{elem}'", line)
            if key and (seq or elem not in PRIMITIVES):
                self.fail(f"key member '{mname}' must be a primitive or string", line)
            if mname in CXX_KEYWORDS:
                self.fail(f"member '{mname}' is a C++ keyword (fastddsgen breaks on it)", line)
            s.members.append(Member(mname, elem, seq, key, line))
        self.take("}")
        self.take(";")
        if not s.members:
            self.fail(f"struct '{name}' is empty")
        self.structs.append(s)

    def check_member_names(self):
        for s in self.structs:
            for m in s.members:
                if m.name.lower() in self.names:
                    self.fail(f"member '{s.name}.{m.name}' is named like '{self.names[m.name.lower()]}' "
                              "(idlc and fastddsgen reject names that match a type, ignoring case)", m.line)


def cxx_type(p, m):
    if m.type in PRIMITIVES:
        base = PRIMITIVES[m.type]
    else:
        base = m.type
    return f"std::vector<{base}>" if m.sequence else base


def default_init(p, m):
    """Numbers and enums start at zero; strings, sequences and structs are default-constructed."""
    if m.sequence or m.type == "string" or m.type in {s.name for s in p.structs}:
        return ""
    return "{}"


def gen_types(p):
    out = ["// Generated by idl/wiregen.py from the IDL: do not edit.", "#pragma once",
           "#include <array>", "#include <concepts>", "#include <cstdint>", "#include <string>",
           "#include <string_view>", "#include <type_traits>", "#include <vector>", "",
           "namespace sintonia::wire {", ""]
    for e in p.enums:
        out.append(f"enum class {e.name} : std::int32_t {{ {', '.join(e.values)} }};")
    out += ["", "// Enumerators, in declaration order, for printing and validation.",
            "template <class E> struct EnumInfo;"]
    for e in p.enums:
        names = ", ".join(f'"{v}"' for v in e.values)
        out.append(f"template <> struct EnumInfo<{e.name}> {{ static constexpr std::array<std::string_view, "
                   f"{len(e.values)}> kNames{{{names}}}; }};")
    out.append("")
    for s in p.structs:
        out.append(f"struct {s.name} {{")
        for m in s.members:
            out.append(f"  {cxx_type(p, m)} {m.name}{default_init(p, m)};")
        out.append(f"  bool operator==(const {s.name}&) const = default;")
        out.append("};")
    out += ["", "// Calls v(name, member) for every member, in IDL order."]
    for s in p.structs:
        out.append(f"template <class S, class V> requires std::same_as<std::remove_const_t<S>, {s.name}>")
        out.append("void visit_fields(S& s, V&& v) {")
        for m in s.members:
            out.append(f'  v("{m.name}", s.{m.name});')
        out.append("}")
    out += ["", "enum class TypeId : std::int32_t { " + ", ".join(s.name for s in p.structs) + " };",
            f"inline constexpr int kTypeCount = {len(p.structs)};", "",
            "// fastddsgen sizes its key buffer for unbounded string keys of at most 255 bytes.",
            "inline constexpr std::size_t kMaxKeyStringBytes = 255;", "",
            "// The registered type name (as both vendors register it), the key fields and the key of a sample.",
            "template <class T> struct TypeInfo;"]
    for idx, s in enumerate(p.structs):
        keys = [m for m in s.members if m.key]
        out.append(f"template <> struct TypeInfo<{s.name}> {{")
        out.append(f"  static constexpr TypeId kId = TypeId::{s.name};")
        out.append(f'  static constexpr std::string_view kName = "{p.module}::{s.name}";')
        out.append(f"  static constexpr bool kKeyed = {'true' if keys else 'false'};")
        names = ", ".join(f'"{k.name}"' for k in keys)
        out.append(f"  static constexpr std::array<std::string_view, {len(keys)}> kKeyFields{{{names}}};")
        checks = " && ".join(f"s.{k.name}.size() <= kMaxKeyStringBytes" for k in keys if k.type == "string")
        out.append(f"  static bool key_fits(const {s.name}&{' s' if checks else ''}) {{ return {checks or 'true'}; }}")
        if keys:
            parts = []
            for k in keys:
                parts.append(f"s.{k.name}" if k.type == "string" else f"std::to_string(s.{k.name})")
            expr = " + '\\x1f' + ".join(parts) if len(parts) > 1 else (
                parts[0] if keys[0].type == "string" else parts[0])
            out.append(f"  static std::string key(const {s.name}& s) {{ return {expr}; }}")
        else:
            out.append(f"  static std::string key(const {s.name}&) {{ return {{}}; }}")
        out.append("};")
    out += ["", "// Calls f.template operator()<T>() for every wire struct T.",
            "template <class F> void for_each_type(F&& f) {"]
    for s in p.structs:
        out.append(f"  f.template operator()<{s.name}>();")
    out += ["}", "", "}  // namespace sintonia::wire", ""]
    return "\n".join(out)


def gen_decls(p, vendor_type):
    """Declarations of every struct converter, so that the backend's templates can call them."""
    out = ["// Generated by idl/wiregen.py from the IDL: do not edit."]
    for s in p.structs:
        vt = vendor_type(s.name)
        out.append(f"void convert(const ::sintonia::wire::{s.name}& s, {vt}& d);")
        out.append(f"void convert(const {vt}& s, ::sintonia::wire::{s.name}& d);")
    out.append("// X(wire type, vendor type) for every struct.")
    out.append("#define SINTONIA_FOR_EACH_WIRE_TYPE(X) \\")
    out.append(" \\\n".join(f"  X({s.name}, {vendor_type(s.name)})" for s in p.structs))
    out.append("")
    return "\n".join(out)


def gen_fields(p, vendor_type, access):
    """Converter pairs per struct; `access` formats a vendor member access. The backend defines
    convert(const From&, To&) for every field kind before including this."""
    out = ["// Generated by idl/wiregen.py from the IDL: do not edit."]
    for s in p.structs:
        vt = vendor_type(s.name)
        out.append(f"void convert(const ::sintonia::wire::{s.name}& s, {vt}& d) {{")
        for m in s.members:
            out.append(f"  convert(s.{m.name}, {access('d', m.name)});")
        out.append("}")
        out.append(f"void convert(const {vt}& s, ::sintonia::wire::{s.name}& d) {{")
        for m in s.members:
            out.append(f"  convert({access('s', m.name)}, d.{m.name});")
        out.append("}")
    out.append("")
    return "\n".join(out)


def main(argv):
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    parser = Parser(argv[1])
    try:
        parser.parse()
    except IdlError as e:
        print(f"wiregen: {e}", file=sys.stderr)
        return 1
    fast_type = lambda n: f"::{parser.module}::{n}"  # noqa: E731
    cyclone_type = lambda n: f"{parser.module}_{n}"  # noqa: E731
    outputs = {
        "types.h": gen_types(parser),
        "fast_decls.inc": gen_decls(parser, fast_type),
        "fast_fields.inc": gen_fields(parser, fast_type, lambda o, m: f"{o}.{m}()"),
        "cyclone_decls.inc": gen_decls(parser, cyclone_type),
        "cyclone_fields.inc": gen_fields(parser, cyclone_type, lambda o, m: f"{o}.{m}"),
    }
    for name, text in outputs.items():
        path = f"{argv[2]}/{name}"
        try:
            if open(path, encoding="utf-8").read() == text:
                continue  # unchanged: keep the timestamp so dependants do not rebuild
        except FileNotFoundError:
            pass
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
