"""The exercise notebooks as nbgrader assignments: every exercise notebook has a source
notebook; ``generate_assignment`` writes exactly the committed student notebook; the
autograder gives the solution full marks and the blank student version zero, with our
checker's explanation in the feedback. Skipped where nbgrader is not installed (the
``course`` extra)."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from tests.nbgrader_tools import COURSE, assignments, copy_course, generate, nbgrader_api, same_notebook

nbformat = pytest.importorskip("nbformat")


def test_every_exercise_notebook_has_a_source_notebook_with_graded_checks():
    student = sorted(path.stem for path in COURSE.glob("*.ipynb"))
    assert student == assignments() and len(student) >= 5
    for assignment in assignments():
        source = nbformat.read(COURSE / "source" / assignment / f"{assignment}.ipynb", as_version=4)
        solutions = [cell for cell in source.cells if cell.metadata.get("nbgrader", {}).get("solution")]
        checks = [cell for cell in source.cells if cell.metadata.get("nbgrader", {}).get("grade")]
        assert solutions and len(checks) == len(solutions), assignment
        for cell in solutions:
            assert "### BEGIN SOLUTION" in cell.source and "### END SOLUTION" in cell.source
            assert cell.metadata["rlnav_exercise"] == cell.metadata["nbgrader"]["grade_id"]
        for cell in checks:
            assert cell.metadata["nbgrader"]["locked"] and cell.metadata["nbgrader"]["points"] > 0
            assert re.fullmatch(r"check_\w+\(\w+\)", cell.source.strip()), cell.source
        imports = "".join(cell.source for cell in source.cells if cell.cell_type == "code")
        assert "from rlnav_edu.exercises." in imports  # the checks are the package's checkers
        assert all(not cell.get("outputs") for cell in source.cells if cell.cell_type == "code")


nbgrader = pytest.importorskip("nbgrader")


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = copy_course(tmp_path_factory.mktemp("nbgrader") / "course")
    api = nbgrader_api(root)
    released = {assignment: generate(api, root, assignment) for assignment in assignments()}
    return root, api, released


@pytest.mark.slow
def test_committed_student_notebooks_are_the_generated_ones(course):
    _, _, released = course
    for assignment, generated in released.items():
        committed = COURSE / f"{assignment}.ipynb"
        assert same_notebook(generated, committed), (
            f"{committed.name} differs from what `nbgrader generate_assignment {assignment}` writes from "
            f"source/{assignment}/; regenerate with `python -m tests.nbgrader_tools`")
        student = json.loads(generated.read_text())
        text = json.dumps(student)
        assert "BEGIN SOLUTION" not in text and "raise NotImplementedError()" in text


@pytest.mark.slow
def test_autograder_gives_the_solution_full_marks_and_a_blank_zero_with_our_explanation(course):
    from nbgrader.api import Gradebook

    root, api, released = course
    for assignment in assignments():
        for student, notebook in (("solution", root / "source" / assignment / f"{assignment}.ipynb"),
                                  ("blank", released[assignment])):
            folder = root / "submitted" / student / assignment
            folder.mkdir(parents=True, exist_ok=True)
            shutil.copy(notebook, folder / f"{assignment}.ipynb")
            for step in (api.autograde, api.generate_feedback):
                result = step(assignment, student)
                assert result["success"], f"{step.__name__} {assignment} {student}: {result.get('error')}"
    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gradebook:
        for assignment in assignments():
            solution = gradebook.find_submission(assignment, "solution")
            blank = gradebook.find_submission(assignment, "blank")
            assert solution.max_score > 0 and solution.score == solution.max_score, assignment
            assert blank.score == 0 and blank.max_score == solution.max_score, assignment
            feedback = (root / "feedback" / "blank" / assignment / f"{assignment}.html").read_text()
            assert "is not implemented yet: replace" in feedback, assignment
            assert "ExerciseFailure" in feedback, assignment
