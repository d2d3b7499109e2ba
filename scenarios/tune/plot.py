"""The picture of a tuning run: optimisation history (left) and parameter importances (right)."""

from __future__ import annotations

from pathlib import Path


def write_plot(study, path: str | Path) -> Path:
    """Draw ``study``'s history and importances to the PNG ``path`` (atomically); return the path.

    History: each completed trial's loss (infeasible trials as red crosses, drawn at the plot's top), and the
    best loss so far. Importances: Optuna's fANOVA importance of each parameter (needs two completed trials
    with different losses; otherwise the panel says so).
    """
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from scenarios.output import write_bytes
    from scenarios.tune.study import completed, optuna_module

    optuna = optuna_module()
    trials = sorted(completed(study), key=lambda t: t.number)
    figure, (history, importance) = plt.subplots(1, 2, figsize=(12, 4.5), dpi=100)
    feasible = [t for t in trials if t.user_attrs.get("feasible", True)]
    infeasible = [t for t in trials if not t.user_attrs.get("feasible", True)]
    if feasible:
        history.plot([t.number for t in feasible], [t.value for t in feasible], "o", label="trial (feasible)")
        top = max(t.value for t in feasible)
        if infeasible:
            history.plot(
                [t.number for t in infeasible], [top] * len(infeasible), "rx", label="infeasible (off scale)"
            )
        best, line = float("inf"), []
        for trial in trials:
            if trial.user_attrs.get("feasible", True):
                best = min(best, trial.value)
            line.append(best)
        history.step([t.number for t in trials], line, where="post", label="best so far")
    elif infeasible:
        history.plot([t.number for t in infeasible], [t.value for t in infeasible], "rx", label="infeasible")
    history.set(
        xlabel="trial", ylabel="loss (failures + time/clearance fraction)", title="Optimisation history"
    )
    history.legend(loc="best")
    history.xaxis.set_major_locator(MaxNLocator(integer=True))
    history.grid(alpha=0.3)
    try:
        scores = optuna.importance.get_param_importances(study)
    except (RuntimeError, ValueError, ZeroDivisionError) as error:
        scores, reason = {}, str(error)
    else:
        reason = "needs trials with different losses"
    if scores and any(v > 0 for v in scores.values()):
        names = list(scores)[::-1]
        importance.barh(names, [scores[n] for n in names], color="tab:blue")
        importance.set(xlabel="importance (fANOVA)", title="Parameter importances")
    else:
        importance.text(0.5, 0.5, f"no importances: {reason}", ha="center", va="center", wrap=True)
        importance.set(title="Parameter importances", xticks=[], yticks=[])
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    plt.close(figure)
    return write_bytes(path, buffer.getvalue())
