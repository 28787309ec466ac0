"""The report being written: its Markdown lines, its tables, its figure files, and the table of
all configs that every input's section carries."""
import os

import matplotlib.pyplot as plt

from .formats import attack_name, strategy_name


class Report:
    def __init__(self, out):
        self.out, self.lines, self.figs = out, [], 0

    def md(self, *lines):
        self.lines.extend(lines)

    def table(self, header, rows):
        self.md("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for r in rows:
            self.md("| " + " | ".join(str(x) for x in r) + " |")
        self.md("")

    def save(self, fig, name, caption):
        fname = f"fig-{name}.png"
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, fname), dpi=110)
        plt.close(fig)
        self.figs += 1
        self.md(f"![{caption}]({fname})", "", f"*{caption}*", "")

    def write(self):
        """Writes report.md into the report directory; returns its path."""
        path = os.path.join(self.out, "report.md")
        with open(path, "w") as f:
            f.write("\n".join(self.lines) + "\n")
        return path


def config_table(rep, inp):
    coma = any(c.info["strategy"] == "coma" or c.summary.get("detection") for c in inp.configs)
    header = ["config", "strategy", "attack", "n", "lambda", "lr", "seeds", "p_sa",
              "win ratio", "baseline win ratio", "consensus std", "consensus norm"]
    if coma:
        header += ["comm. interval adv.", "comm. interval honest", "detection latency (ep.)",
                   "false-alarm rate"]
    rows = []
    for c in inp.configs:
        r = [c.label, strategy_name(c), attack_name(c), c.info["n"], c.info["lambda"],
             c.info["lr"], c.seeds, c.pm("p_sa", 100, "%.2f", "%"), c.pm("win_ratio"),
             c.pm("baseline_win_ratio"), c.pm("consensus_std"), c.pm("consensus_norm")]
        if coma:
            r += [c.pm("mean_comm_adversarial", 1, "%.1f"), c.pm("mean_comm_honest", 1, "%.1f"),
                  c.pm("detection_latency_episodes", 1, "%.0f"),
                  c.pm("detection_false_alarm_rate", 100, "%.2f", "%")]
        rows.append(r)
    rep.table(header, rows)
