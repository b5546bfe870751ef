"""The lecture, word for word: every quotation credited to the slides is their text.

``lessons/LECTURE.md`` is the project's copy of the course's slides as text, under the
project's list of the steps' tags; the copy is checked unchanged against the sha256 its
first line records. Only its slides' part counts as the lecture: the lines between its
two ``---`` rules, without the transcriber's marks (the ``(Caption:)`` labels and the
description of the roulette figure). The provenance note, the tags, the transcriber's
introduction and the list of scan corrections are not the slides' words, so a quotation
of them fails.

A quotation credited to the lecture is, in ``photonmap/``, ``lessons/`` (the sources in
``lessons/src/`` and the Markdown pages), ``README.md``, ``tests/``, ``benchmarks/`` and
``scenes/``:

- a span in italic quotation marks, ``*"..."*``, with "lecture" or "slide" in the 300
  characters before it;
- a span in plain double quotes with "lecture" or "slide" in the 48 characters before it;
- in a lesson (a file under ``lessons/``), every ``*"..."*`` and every block quote (a
  Markdown ``> ...``), credited or not: a lesson's quotations are the lecture's;
- of two words or more. (The course's ``check_quotes.py`` finds the same spans of five
  words or more; this test finds those, by the same rules, and the short ones as well,
  such as a two-word phrase put in the lecture's mouth.)

A quotation holds when its words, in order, are a run of the slides' words: case,
punctuation, apostrophes, Markdown and comment marks and line breaks are ignored, and
``...`` (or ``…``) stands for words left out, the parts then appearing in that order.

The step modules: each names its slide step (1A ... 2D) on its docstring's first line,
quotes that step's own words from the slides, and ends with a "Beyond the lecture"
paragraph; a module that is all beyond the slides (shadow rays, final gathering) says so
on its first line, with the step it goes beyond. The tag of each step is also in
LECTURE.md's list, in the README's step table, in its lesson's title and on its tests
(the registered markers ``step_1A`` ... ``step_2D``: ``pytest -m step_2C`` runs the
radiance estimate's tests), so ``grep -r 1B`` finds the slide, the code, the lesson and
its tests.
"""

import ast
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LECTURE = ROOT / "lessons" / "LECTURE.md"
THIS_FILE = Path(__file__).resolve()   # the checker: its strings name the lecture, its
                                       # planted quotations are tested below

# Where quotations are looked for
SOURCES = ("photonmap", "lessons", "README.md", "tests", "benchmarks", "scenes")
SUFFIXES = (".py", ".md", ".toml")
CREDIT = ("lecture", "slide")

# The slides' steps: tag -> (the step module, the lesson that teaches it)
STEPS = {
    "1A": ("photonmap/emit.py", "01_emit"),
    "1B": ("photonmap/scatter.py", "02_scatter"),
    "1C": ("photonmap/store.py", "03_store"),
    "2A": ("photonmap/render.py", "06a_eye_rays"),
    "2B": ("photonmap/specular.py", "06b_specular"),
    "2C": ("photonmap/gather.py", "04_gather"),
    "2D": ("photonmap/caustics.py", "05_caustics"),
}
# Modules that go beyond the slides, and the step each goes beyond
BEYOND = {"photonmap/direct.py": "2B", "photonmap/finalgather.py": "2C"}

# A quote mark that opens a quotation, and one that closes it (as check_quotes.py has them)
OPENING = r'(?<![\w"“”])["“](?=[^\s"“”])'
CLOSING = r'(?<=[^\s"“”])["”](?![\w"“”])'


def span_patterns(italic_least, plain_least):
    """The italic ``*"..."*`` and the plain ``"..."`` patterns, spans of at least so many
    characters."""
    italic = re.compile(r"\*" + OPENING + rf'([^"“”]{{{italic_least},1200}}?)' + CLOSING
                        + r"\*")
    plain = re.compile(OPENING + rf'([^"“”]{{{plain_least},600}}?)' + CLOSING)
    return italic, plain


CHECK_QUOTES = span_patterns(10, 20)       # check_quotes.py's spans, five words or more
SHORT = span_patterns(2, 2)                # and the short ones, two words or more
BLOCK_QUOTE = re.compile(r"^(?:# )?>[ \t]?(.*)$", re.M)   # "> ..." in Markdown or a lesson


# The lecture's words

def words(text):
    """The words of ``text``: lower case, apostrophes dropped, everything else a break."""
    text = text.lower().replace("’", "'").replace("'", "")
    return re.findall(r"[a-z0-9_]+", text)


def slides_part(text):
    """The part of LECTURE.md between its two ``---`` rules, as it is written."""
    parts = re.split(r"^---[ \t]*$", text, flags=re.M)
    if len(parts) != 3:
        raise ValueError("LECTURE.md: expected the slides between two '---' lines")
    return parts[1]


def slides_text(text):
    """The slides' words in LECTURE.md: its slides' part without the transcriber's
    ``(Caption:)`` labels and figure description."""
    slides = slides_part(text).replace("(Caption:)", "")
    return re.sub(r"\(Figure:[^)]*\)", "", slides)


def lecture_words():
    return words(slides_text(LECTURE.read_text(encoding="utf-8")))


def holds(quote, lecture):
    """True if the words of ``quote`` are a run of ``lecture`` (a list of words), each part
    between ellipses found after the one before it."""
    text = " " + " ".join(lecture) + " "
    position = 0
    for part in re.split(r"\.\.\.|…", quote):
        part_words = words(part)
        if not part_words:
            continue
        found = text.find(" " + " ".join(part_words) + " ", position)
        if found < 0:
            return False
        position = found + 1
    return True


# Finding the quotations

@dataclass(frozen=True)
class Quotation:
    path: str          # relative to the repository
    line: int
    text: str

    def __str__(self):
        return f"{self.path}:{self.line}: \"{' '.join(self.text.split())[:110]}\""


def credited(text, start, reach):
    before = text[max(0, start - reach):start].lower()
    return any(word in before for word in CREDIT)


def find_quotations(text, path, lesson=False):
    """Every quotation credited to the lecture in ``text`` (the file ``path``).

    ``lesson``: the file is a lesson's, whose italic quotations and block quotes are the
    lecture's whether credited or not.
    """
    found = {}                          # (start, end) of the quoted words -> Quotation

    def add(start, end, quote, least_words):
        if len(words(quote)) < least_words:
            return
        if any(start <= other < end or other <= start < other_end
               for other, other_end in found):
            return                      # found already, or inside one found already
        found[start, end] = Quotation(path, text.count("\n", 0, start) + 1, quote)

    for (italic, plain), least_words in ((CHECK_QUOTES, 5), (SHORT, 2)):
        for match in italic.finditer(text):
            if lesson or credited(text, match.start(), 300):
                add(match.start(1), match.end(1), match.group(1), least_words)
        for match in plain.finditer(text):
            if credited(text, match.start(), 48):
                add(match.start(1), match.end(1), match.group(1), least_words)
    if lesson:
        for start, end, quote in block_quotes(text):
            add(start, end, quote, 2)
    return sorted(found.values(), key=lambda quotation: quotation.line)


def block_quotes(text):
    """(start, end, text) of each run of consecutive ``> `` lines, with its Markdown marks
    (``*``, quote marks) taken off."""
    lines = list(BLOCK_QUOTE.finditer(text))
    runs, run = [], []
    for match in lines:
        if run and text.count("\n", run[-1].end(), match.start()) != 1:
            runs.append(run)
            run = []
        run.append(match)
    if run:
        runs.append(run)
    quotes = []
    for run in runs:
        body = " ".join(match.group(1) for match in run)
        quotes.append((run[0].start(1), run[-1].end(1), re.sub(r'[*"“”]', " ", body)))
    return quotes


def project_files():
    files = []
    for name in SOURCES:
        root = ROOT / name
        candidates = [root] if root.is_file() else sorted(root.rglob("*"))
        files += [path for path in candidates
                  if path.is_file() and path.suffix in SUFFIXES
                  and path not in (LECTURE, THIS_FILE)
                  and ".ipynb_checkpoints" not in path.parts]
    return files


def project_quotations():
    quotations = []
    for path in project_files():
        relative = path.relative_to(ROOT)
        lesson = relative.parts[0] == "lessons"
        quotations += find_quotations(path.read_text(encoding="utf-8", errors="replace"),
                                      relative.as_posix(), lesson=lesson)
    return quotations


# The project's quotations

def test_the_lecture_copy_holds_the_slides():
    """LECTURE.md's slides' part: the two passes, steps A-D, word for word."""
    lecture = lecture_words()
    assert holds("Photons fire through the scene (re-use that raytracer, folks.)", lecture)
    assert holds("Caustics can be calculated directly here from the photon map.", lecture)
    assert 500 < len(lecture) < 800, len(lecture)    # the slides' 618, not the file's 900
    text = LECTURE.read_text(encoding="utf-8")
    first_line = text.splitlines()[0]
    assert "shared/lecture.md" in first_line               # where the copy comes from
    # and the copy is unchanged: from "# The lecture" on, the bytes of shared/lecture.md
    recorded = re.search(r"sha256 ([0-9a-f]{64})", first_line).group(1)
    copy = text[text.index("\n# The lecture") + 1:]
    assert hashlib.sha256(copy.encode("utf-8")).hexdigest() == recorded


def test_every_quotation_credited_to_the_lecture_is_its_words():
    lecture = lecture_words()
    quotations = project_quotations()
    assert len(quotations) >= len(set(module for module, _ in STEPS.values()))
    wrong = [str(quotation) for quotation in quotations if not holds(quotation.text, lecture)]
    assert not wrong, "\n".join(['quotations not in the slides:'] + wrong)


def module_docstring(relative):
    return ast.get_docstring(ast.parse((ROOT / relative).read_text(encoding="utf-8")))


def step_texts():
    """{tag: the slides' words of that step}: the items A-D under "1. Photon scattering"
    and "2. Rendering"."""
    slides = slides_part(LECTURE.read_text(encoding="utf-8"))
    texts = {}
    for number, title in (("1", "Photon scattering"), ("2", "Rendering")):
        section = slides.split(f"{number}. {title}", 1)[1].split("(Caption:", 1)[0]
        section = section.split("## Slide", 1)[0]
        for letter, item in re.findall(r"^\s*([A-D])\.\s(.*?)(?=^\s*[A-D]\.\s|\Z)", section,
                                       flags=re.M | re.S):
            texts[number + letter] = item
    return texts


def test_the_slides_have_the_seven_steps():
    assert sorted(step_texts()) == sorted(STEPS)
    assert words(step_texts()["1B"])[:4] == ["photons", "fire", "through", "the"]


@pytest.mark.parametrize("tag", sorted(STEPS))
def test_step_module_names_its_step_and_quotes_it(tag):
    module, _ = STEPS[tag]
    docstring = module_docstring(module)
    assert docstring, f"{module} has no docstring"
    first_line = docstring.splitlines()[0]
    assert re.search(rf"\b{tag}\b", first_line), (
        f"{module}: its first line does not name step {tag}: {first_line!r}")
    own = words(step_texts()[tag])
    quotations = find_quotations(docstring, module)
    assert any(holds(quotation.text, own) for quotation in quotations), (
        f"{module}: no quotation of step {tag}'s own words, "
        f"{' '.join(step_texts()[tag].split())!r}")


@pytest.mark.parametrize("module", sorted({m for m, _ in STEPS.values()}))
def test_step_module_ends_with_beyond_the_lecture(module):
    """The last paragraph begins "Beyond the lecture", or only its list or its equations
    (indented) follow it."""
    paragraphs = [p for p in re.split(r"\n\s*\n", module_docstring(module)) if p.strip()]
    beyond = [i for i, p in enumerate(paragraphs) if p.startswith("Beyond the lecture")]
    assert beyond, f"{module}: its docstring has no 'Beyond the lecture' paragraph"
    after = paragraphs[beyond[-1] + 1:]
    assert all(p.startswith(("- ", " ")) for p in after), (
        f"{module}: its docstring does not end with its 'Beyond the lecture' paragraph")


@pytest.mark.parametrize("module, tag", sorted(BEYOND.items()))
def test_a_module_beyond_the_slides_names_the_step_it_extends(module, tag):
    first_line = module_docstring(module).splitlines()[0]
    assert re.search(rf"\b{tag}\b", first_line) and "beyond" in first_line.lower(), first_line


def test_no_step_is_numbered_the_old_way():
    """The slides number the steps 1A-1C and 2A-2D; "Step 4" is no step of theirs."""
    paths = sorted({ROOT / m for m, _ in STEPS.values()} | {ROOT / m for m in BEYOND}
                   | set((ROOT / "lessons" / "src").glob("*.py"))
                   | {ROOT / "README.md", ROOT / "lessons" / "ASSIGNMENTS.md"})
    old = re.compile(r"\b(?:step|steps|lecture step)\s+[1-6]\b(?![A-D])", re.I)
    numbered = [f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}: {m.group()}"
                for path in paths
                for text in [path.read_text(encoding="utf-8")]
                for m in old.finditer(text)]
    numbered += [f"{path.relative_to(ROOT)}: {m.group()}"
                 for path in paths for m in re.finditer(r"\b(?:first|second|third|fourth|"
                                                        r"fifth|sixth) lecture step\b",
                                                        path.read_text(encoding="utf-8"), re.I)]
    assert not numbered, "\n".join(numbered)


# The tags: slide, code, lesson and tests

@pytest.mark.parametrize("tag", sorted(STEPS))
def test_step_tag_is_in_the_slides_the_readme_the_lesson_and_the_tests(tag):
    module, lesson = STEPS[tag]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    readme_rows = [line for line in readme.splitlines()
                   if line.startswith("|") and f"`{module}`" in line]
    assert any(re.search(rf"\b{tag}\b", row) for row in readme_rows), (
        f"README.md: the step table's row for {module} does not carry {tag}")
    source = (ROOT / "lessons" / "src" / f"{lesson}.py").read_text(encoding="utf-8")
    title = next(line for line in source.splitlines() if line.startswith("# # "))
    assert re.search(rf"\b{tag}\b", title), f"lessons/src/{lesson}.py's title lacks {tag}"
    marked = [path.name for path in sorted((ROOT / "tests").glob("test_*.py"))
              if re.search(rf"\bpytest\.mark\.step_{tag}\b", path.read_text(encoding="utf-8"))]
    assert marked, f"no test carries the marker step_{tag}"
    tags = [line for line in LECTURE.read_text(encoding="utf-8").splitlines()
            if line.startswith(f"- {tag}: ")]
    assert tags and f"`{module}`" in tags[0], f"LECTURE.md's list of tags lacks {tag}"


def test_step_markers_are_registered():
    """pyproject.toml registers step_1A ... step_2D, so ``pytest -m step_1B`` selects."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    for tag in STEPS:
        assert re.search(rf'"step_{tag}:', text), f"marker step_{tag} is not registered"


# The checker itself, on planted quotations

QUOTE = '"'          # written apart, so that this file's own source holds no quotation


def test_a_planted_misquote_is_caught():
    lecture = lecture_words()
    # the design notes' paraphrase of step 1B, once credited to the slides
    planted = (f"The lecture: *{QUOTE}Photons are traced through the scene with the same "
               f"ray tracer that renders.{QUOTE}*")
    [quotation] = find_quotations(planted, "planted.py")
    assert not holds(quotation.text, lecture)
    # the slide's own words, in the same place, hold
    true = (f"The lecture: *{QUOTE}Photons fire through the scene (re-use that raytracer, "
            f"folks.){QUOTE}*")
    [quotation] = find_quotations(true, "true.py")
    assert holds(quotation.text, lecture)


def test_ellipsis_stands_for_left_out_words_in_order():
    lecture = lecture_words()
    assert holds("Wherever energy is absorbed, cache the location ... of the photon in the "
                 "photon map", lecture)
    assert holds("Photon mapping is a two-pass algorithm … a kd-tree is often used", lecture)
    # the parts out of order, or a word changed inside a part, fail
    assert not holds("a kd-tree is often used ... Wherever energy is absorbed", lecture)
    changed = 'Wherever light is absorbed, cache the location ...'
    assert not holds(changed, lecture)
    # case, punctuation, apostrophes and line breaks do not matter
    assert holds("you're going to be\n# > FIRING millions of photons", lecture)


def test_what_counts_as_a_quotation_credited_to_the_lecture():
    fake = " ".join(["the", "scene", "is", "rendered", "twice", "over", "by", "the", "renderer"])
    # italic within 300 characters of "lecture"; plain within 48 characters of "slide"
    italic = f"As the lecture puts it{'.' * 200} *{QUOTE}{fake}{QUOTE}*"
    plain = f"The slides say {QUOTE}{fake}{QUOTE}."
    far = f"The slides say{'.' * 60} {QUOTE}{fake}{QUOTE}."
    uncredited = f"A user says {QUOTE}{fake}{QUOTE}."
    short = f"the lecture's {QUOTE}edge bias{QUOTE}"
    one_word = f"the lecture's {QUOTE}bias{QUOTE}"
    assert [q.text for q in find_quotations(italic, "x.py")] == [fake]
    assert [q.text for q in find_quotations(plain, "x.py")] == [fake]
    assert find_quotations(far, "x.py") == []
    assert find_quotations(uncredited, "x.py") == []
    assert [q.text for q in find_quotations(short, "x.py")] == ["edge bias"]
    assert find_quotations(one_word, "x.py") == []
    assert not holds("edge bias", lecture_words())


def test_a_lessons_quotations_are_the_lectures_credited_or_not():
    lesson = ("# %% [markdown]\n" + "# # Lesson 9 — a title\n#\n"
              f"# > *{QUOTE}Photons are traced through the scene with the same ray\n"
              f"# > tracer that renders.{QUOTE}*\n#\n# Some prose.\n#\n"
              "# > *Photon mapping trades noise for bias.*\n")
    quotations = find_quotations(lesson, "lessons/src/09.py", lesson=True)
    texts = [" ".join(q.text.split()) for q in quotations]
    assert texts[0] == ("Photons are traced through the scene with the same ray # > "
                        "tracer that renders.")
    assert "Photon mapping trades noise for bias." in texts[-1]
    assert [q.line for q in quotations] == [4, 9]
    assert not any(holds(q.text, lecture_words()) for q in quotations)
    assert find_quotations(lesson, "photonmap/x.py", lesson=False) == []


def test_the_transcribers_notes_are_not_the_lecture():
    lecture = lecture_words()
    assert not holds("Quote the lecture only from this text, word for word", lecture)
    assert not holds("a bar from 0 to 1 split into p_d, p_s, p_t and the rest", lecture)
    assert not holds("Obvious scanning errors are corrected", lecture)
    assert holds("This is a photo of a real pepper-shaker.", lecture)
