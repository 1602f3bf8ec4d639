"""Result tables: the paper's "Comparison of vision configurations", the R_s cross-evaluation grid,
and the teacher check (the reproduction issue's teacher target).

Inputs are `metrics.summarize_runs(...)` dicts; the "overall" block is what the tables show (the JSON
keeps the whole summary, per terrain and per run included). Every file carries a header dict with at
least the card, the checkpoints (with their training budgets) and the command that produced it.
Against the paper every comparison gives z = (ours − paper) / √(SE_ours² + SE_paper²) (metrics.z_score;
"agrees": |z| < 2); within a table, two cells on the same tiles are compared by a paired bootstrap of
their difference over the tiles (metrics.paired_difference). A summary written before the runs' tile
sums were kept (the results of commit a36ef32 and before) has neither: its cells read "—".
NaN (undefined metric) is written as null in JSON, empty in CSV and "—" in Markdown; a row or cell
that was not evaluated is written the same way.

One module per table kind (comparison, seed_spread, rs_grid, teacher_check), each defining its table,
computing its cells, writing it and merging runs of it; `core` holds what they share.
"""

from legged_gym.eval.tables.comparison import (COMPARISON_COLUMNS, COMPARISON_ROWS, PAPER_COMPARISON, check_table,
                                               comparison_markdown, merge_comparisons, write_comparison)
from legged_gym.eval.tables.core import check_source_header
from legged_gym.eval.tables.rs_grid import (GRID_STATS, R_S_VALUES, check_grid, grid_results, merge_rs_grids, rs_claims,
                                            rs_grid, write_rs_grid)
from legged_gym.eval.tables.seed_spread import seed_spread, write_seed_spread
from legged_gym.eval.tables.teacher_check import TEACHER_CHECK_TILES, teacher_check_rows, write_teacher_check

__all__ = ["COMPARISON_COLUMNS", "COMPARISON_ROWS", "GRID_STATS", "PAPER_COMPARISON", "R_S_VALUES",
           "TEACHER_CHECK_TILES", "check_grid", "check_source_header", "check_table", "comparison_markdown",
           "grid_results", "merge_comparisons", "merge_rs_grids", "rs_claims", "rs_grid", "seed_spread",
           "teacher_check_rows", "write_comparison", "write_rs_grid", "write_seed_spread", "write_teacher_check"]
