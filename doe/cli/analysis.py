"""`doe anova` and `doe multcompare`: the analysis engine on any CSV or Parquet table."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..core.errors import DoeError


class ManyValues(click.Option):
    """An option that takes every following word up to the next option: `--factors A B C`.

    Click has no variadic options; this keeps the MATLAB-like command line the issue asks for
    (repeating the option, `--factors A --factors B`, works too).
    """

    def __init__(self, *args, **kwargs):
        kwargs["multiple"] = True
        super().__init__(*args, **kwargs)

    def add_to_parser(self, parser, ctx):
        super().add_to_parser(parser, ctx)
        option = next(parser._long_opt[name] for name in self.opts if name in parser._long_opt)
        single = option.process

        def process(value, state):
            single(value, state)
            while state.rargs and not state.rargs[0].startswith("-"):
                single(state.rargs.pop(0), state)

        option.process = process


def read_table(path: str, factors: list[str], *, as_text: bool = True):
    """A CSV or Parquet file as a DataFrame, factor columns as text (levels 1, 2, 3 stay labels);
    `as_text=False` keeps them as read (ART checks that no factor is a continuous number)."""
    import pandas as pd

    from analysis.design import level_str

    file = Path(path)
    if not file.is_file():
        raise DoeError(f"{path}: no such file")
    try:
        if file.suffix.lower() in (".parquet", ".pq"):
            df = pd.read_parquet(file)
        else:
            present = pd.read_csv(file, nrows=0).columns
            df = pd.read_csv(file, dtype={f: str for f in factors if f in present and as_text},
                             sep=None if file.suffix.lower() != ".csv" else ",", engine="python")
    except Exception as error:  # any reader failure is the user's file, reported in one line
        raise DoeError(f"{path}: cannot read the table ({type(error).__name__}: "
                       f"{str(error).splitlines()[0] if str(error) else 'unreadable'})") from None
    for name in factors if as_text else []:
        if name in df.columns:
            df[name] = df[name].map(lambda v: v if v is None or v != v else level_str(v))
    return df


def _model_arg(text: str):
    return int(text) if text.strip().isdigit() else text


def _screening_text(screening) -> list[str]:
    from . import model_output

    lenth = screening.lenth
    return ["Effects of the two-level design (Lenth 1989: PSE "
            f"{lenth.pse:.6g}, ME {lenth.me:.6g}, SME {lenth.sme:.6g} on {lenth.df:.4g} df, "
            f"alpha {lenth.alpha}):",
            model_output.text_table(_screening_rows(screening, most_aliases=3))]


def _screening_rows(screening, most_aliases: int | None = None) -> list[dict]:
    """Effect rows; `most_aliases` shortens a saturated design's alias lists (thousands of
    terms) to their first few for the text."""
    from analysis.fit import records

    rows = records(screening.effects, ["term", "effect", "t_pse", "active_me", "active_sme",
                                       "aliases"])
    for row in rows if most_aliases else []:
        aliases = [a for a in row["aliases"].split(", ") if a]
        if len(aliases) > most_aliases:
            row["aliases"] = ", ".join(aliases[:most_aliases]) + f", … ({len(aliases)} in all)"
    return rows


def _screening_json(screening) -> dict:
    lenth = screening.lenth
    return {"pse": lenth.pse, "me": lenth.me, "sme": lenth.sme, "df": lenth.df,
            "alpha": lenth.alpha, "effects": _screening_rows(screening)}


def common_options(func):
    func = model_options(func)
    func = click.option("--json", "as_json", is_flag=True, help="print one JSON object")(func)
    func = click.option("--order", "orders", multiple=True, metavar="F=a,b,c",
                        help="level order of factor F (first = baseline/control; repeat per "
                             "factor)")(func)
    func = click.option("--model", default=None,
                        help="linear (default) | interaction | full | K (all terms up to K-way) "
                             "| terms such as \"A,B,A*B\"; not with --family art (ART fits the "
                             "full factorial)")(func)
    func = click.option("--factors", cls=ManyValues, required=True,
                        help="factor columns (categorical, even when numeric)")(func)
    func = click.option("--response", required=True, help="response column")(func)
    return click.argument("data", type=click.Path(dir_okay=False))(func)


def model_options(func):
    func = click.option("--ddf", type=click.Choice(["satterthwaite", "kenward-roger"]),
                        default=None, help="with --random: denominator df of the mixed model "
                        "(default satterthwaite)")(func)
    func = click.option("--random-interactions", is_flag=True,
                        help="with --random: also random interactions of the blocks with every "
                             "fixed factor")(func)
    func = click.option("--random", cls=ManyValues,
                        help="random blocking factor(s), e.g. SET: a linear mixed model (REML, "
                             "Satterthwaite df); with --family art, ART on the mixed model")(func)
    func = click.option("--trials", help="with --family binomial: the column of trials n (the "
                                         "response column holds the successes k <= n)")(func)
    return click.option("--family", type=click.Choice(FAMILIES), default="gaussian",
                        show_default=True, help="gaussian: anovan; binomial / quasibinomial: "
                        "logistic model of successes of --trials; art: aligned rank "
                        "transform")(func)


FAMILIES = ["gaussian", "binomial", "quasibinomial", "art"]


class Options:
    """The model options of one command line, checked together: which model they name
    (analysis.models.ModelChoice) and the settings it is fitted with."""

    def __init__(self, family, trials, random, random_interactions, model, sstype, orders,
                 factors, ddf=None):
        from analysis.registry import entry

        self.family, self.trials = family, trials
        self.random, self.random_interactions = list(random or []), random_interactions
        check_options(family, trials, self.random)
        if random_interactions and not self.random:
            raise DoeError("--random-interactions needs --random (e.g. --random SET)")
        self.kind = ("binomial" if family in ("binomial", "quasibinomial") else
                     "art" if family == "art" else "mixed" if self.random else "anovan")
        model_entry = entry(self.kind)
        if model is not None and not model_entry.takes_model:
            raise DoeError(f"--model does not apply to --family {family}: it always fits the "
                           "full factorial of the factors")
        if sstype is not None and int(sstype) not in model_entry.sstypes:
            raise DoeError(f"--sstype {sstype} does not apply to the {self.kind} model (it "
                           f"tests type {' or '.join(map(str, model_entry.sstypes))})")
        if ddf is not None and self.kind != "mixed":
            raise DoeError("--ddf goes with --random (the mixed model's denominator df)")
        self.ddf = ddf or "satterthwaite"
        self.model = _model_arg(model) if model is not None else "linear"
        self.sstype = int(sstype) if sstype is not None else 3
        self.levels = _orders(orders, list(factors) + self.random)

    def choice(self, response: str):
        from analysis.models import ModelChoice

        blocks = tuple(self.random)
        if self.kind == "binomial":
            return ModelChoice("binomial", f"--family {self.family}: a logistic model of "
                               f"{response} of {self.trials}", self.family, response,
                               self.trials)
        reasons = {"art": "--family art: aligned rank transform ANOVA",
                   "mixed": f"--random {' '.join(blocks)}: linear mixed model (REML)",
                   "anovan": "n-way ANOVA (anovan)"}
        return ModelChoice(self.kind, reasons[self.kind], random=blocks)

    def spec(self, ctype="tukey-kramer", alpha=0.05):
        from analysis.registry import ModelSpec

        return ModelSpec(model=self.model, sstype=self.sstype, ctype=ctype, alpha=alpha,
                         family=self.family, random=tuple(self.random),
                         random_interactions=self.random_interactions, levels=self.levels,
                         ddf=self.ddf)


def check_options(family: str, trials, random) -> None:
    """One clear error for options that do not go together."""
    binomial = family in ("binomial", "quasibinomial")
    if binomial and not trials:
        raise DoeError(f"--family {family} needs --trials N_COLUMN (the response column is then "
                       "the count of successes)")
    if trials and not binomial:
        raise DoeError("--trials goes with --family binomial or quasibinomial")
    if binomial and random:
        raise DoeError("--random with --family binomial would need a generalised linear mixed "
                       "model, which sfm-doe does not fit; use --family gaussian or art")


def _orders(orders, factors: list[str]) -> dict | None:
    """`--order F=a,b,c` options as a levels dict; one clear error for a malformed one."""
    levels = {}
    for text in orders:
        name, sep, values = str(text).partition("=")
        if not sep or not name or not values:
            raise DoeError(f"--order {text}: expected FACTOR=level1,level2,...")
        if name not in factors:
            raise DoeError(f"--order {text}: '{name}' is not one of the factors "
                           f"{', '.join(factors)}")
        levels[name] = [v.strip() for v in values.split(",")]
    return levels or None


def _fit(data, response, factors, options: Options, ctype="tukey-kramer", alpha=0.05):
    """The registry's fit of the options' model (a constant response blanked, the binomial
    model's own constant rule kept) and the table it was fitted on."""
    from analysis.mixed import check_random
    from analysis.registry import fit_response
    from doe.core.threads import single_threaded_blas

    factors = list(factors)
    if options.random:
        check_random(factors, options.random)
    table = read_table(data, factors + options.random, as_text=options.family != "art")
    with single_threaded_blas():
        fit, note = fit_response(table, response, factors, options.spec(ctype, alpha),
                                 options.choice(response), coerce_sstype=False,
                                 own_constant_rule=True)
    return fit, note, table


def _screening(table, response, factors, fit, options: Options):
    """Effects, Lenth's PSE and margins of error for an unreplicated two-level table (no error
    df left), else None."""
    from analysis.effects import screening
    from analysis.errors import AnalysisError

    if fit.kind != "anovan" or fit.df_error > 0:
        return None
    try:
        return screening(table, response, list(factors), levels=options.levels)
    except AnalysisError:  # not a regular two-level design: the ANOVA table says all there is
        return None


@click.command("anova")
@common_options
@click.option("--sstype", type=click.Choice(["1", "2", "3"]), default=None,
              help="type of sums of squares (default 3)")
def anova(data, response, factors, model, orders, as_json, family, trials, random,
          random_interactions, ddf, sstype):
    """n-way ANOVA of a table, like MATLAB anovan (sum-to-zero contrasts, empty cells flagged,
    effect sizes); with --family binomial --trials N an analysis of deviance, with --random SET
    a linear mixed model, with --family art the aligned rank transform. An unreplicated
    two-level table also gets its effects with Lenth's PSE. JSON: see doe.cli.model_output."""
    from . import model_output  # the statistics engine: imported by the commands that use it

    options = Options(family, trials, random, random_interactions, model, sstype, orders,
                      factors, ddf)
    fit, _, table = _fit(data, response, factors, options)
    screening = _screening(table, response, factors, fit, options)
    if as_json:
        doc = model_output.fit_json(fit, options.model)
        if screening is not None:
            doc["screening"] = _screening_json(screening)
        click.echo(json.dumps(doc))
        return
    click.echo(model_output.fit_text(fit, _screening_text(screening) if screening else None))


@click.command("multcompare")
@common_options
@click.option("--dimension", cls=ManyValues, required=True,
              help="factor(s) whose marginal means are compared")
@click.option("--ctype", default="tukey-kramer", show_default=True,
              help="tukey-kramer | dunnett (needs --control) | bonferroni | holm | dunn-sidak | "
                   "lsd | scheffe")
@click.option("--control", default=None, metavar="F=LEVEL",
              help="compare every level with this one (Dunnett's many-to-one family), e.g. "
                   "EN=OR; 'a,b' levels for several dimensions")
@click.option("--alternative", type=click.Choice(["two-sided", "greater", "less"]),
              default="two-sided", show_default=True,
              help="one-sided tests against the control")
@click.option("--alpha", type=float, default=0.05, show_default=True, help="significance level")
def multcompare(data, response, factors, model, orders, as_json, family, trials, random,
                random_interactions, ddf, dimension, ctype, control, alternative, alpha):
    """Comparisons of population marginal means, like MATLAB multcompare on anovan: all pairs
    or, with --control, each level against it (--ctype dunnett); with --family / --random those
    of that model (odds ratios for binomial, Satterthwaite df for mixed, ART-C contrasts for
    art), adjusted by --ctype for every model."""
    from analysis.models import blank_comparison

    from . import model_output

    options = Options(family, trials, random, random_interactions, model, None, orders,
                      factors, ddf)
    dims = list(dimension)
    level = _control_level(control, dims)
    fit, note, _ = _fit(data, response, factors, options, ctype, alpha)
    comparison = fit.compare(dims, ctype=ctype, control=level, alpha=alpha,
                             alternative=alternative)
    if note or fit.tests()["p"].isna().all():  # a constant response: no comparison either
        comparison = blank_comparison(comparison)
    if as_json:
        doc = model_output.comparison_json(comparison)
        if fit.kind == "anovan":  # the anovan keys documented before the other models came
            doc.update(critical_value=model_output.plain(comparison.critical_value),
                       df_error=int(comparison.df_error), mse=model_output.plain(comparison.mse))
        click.echo(json.dumps(doc))
        return
    click.echo(model_output.comparison_text(comparison))


def _control_level(control, dims: list[str]):
    """`--control F=LEVEL` (or a bare level) as the level the engine compares against."""
    if control is None:
        return None
    name, sep, level = str(control).partition("=")
    if not sep:
        return control
    if name != ",".join(dims) and name not in dims:
        raise DoeError(f"--control names factor '{name}', which is not the --dimension "
                       f"{', '.join(dims)}")
    return level


COMMANDS = [anova, multcompare]
