#!/usr/bin/env python3
"""apsolve report's pages opened in a real browser (headless Chromium through Selenium and
chromedriver): the Figure-1 report, a traffic --compare report with a simulation (the returns' histogram
around the exact objective), a step-bounded property's report (one rule per step) and a
solution carrying a property's result. Asserts on the rendered DOM (the objective's digits, SVG
plots with marks, the convergence per iteration and per evaluation cycle, one policy column per
phase, the search box), that the console has no error
and that the page made no network request. Fails (never skips) when Chromium, chromedriver or
Selenium is missing: tools/setup.sh installs them.

usage: report_browser.py --bin BUILD/bin --source SOURCE --scratch DIR [--screenshot PNG]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*cmd, cwd=None, expect=(0, 1)):
    p = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=cwd)
    if p.returncode not in expect:
        sys.exit(f"report_browser: {' '.join(map(str, cmd))} exited {p.returncode}:\n{p.stdout}")
    return p


def find_browser():
    for name in ("chromium", "chromium-browser", "chromium-headless-shell", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    for path in ("/usr/lib/chromium/chromium", "/usr/lib/chromium/headless_shell",
                 "/usr/lib/chromium-headless-shell/chromium-headless-shell"):
        if os.access(path, os.X_OK):
            return path
    return None


def import_selenium():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        # Debian's python3-selenium lives in the system interpreter's dist-packages; another
        # python3 first on the PATH (a virtualenv, pyenv) does not see it.
        system = "/usr/bin/python3"
        if os.access(system, os.X_OK) and os.path.realpath(sys.executable) != os.path.realpath(system) \
                and "REPORT_BROWSER_REEXEC" not in os.environ:
            os.environ["REPORT_BROWSER_REEXEC"] = "1"
            os.execv(system, [system, *sys.argv])
        sys.exit("report_browser: python3-selenium is missing (tools/setup.sh installs it)")
    return webdriver, Service


def open_browser(webdriver, Service):
    browser = find_browser()
    driver_path = shutil.which("chromedriver") or (
        "/usr/bin/chromedriver" if os.access("/usr/bin/chromedriver", os.X_OK) else None)
    if not browser or not driver_path:
        sys.exit("report_browser: Chromium or chromedriver is missing "
                 "(tools/setup.sh installs chromium and chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1200,1600", "--hide-scrollbars", "--no-first-run",
              "--disable-background-networking", "--disable-component-update"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=driver_path), options=opts)


def load(driver, page):
    url = page.resolve().as_uri()
    driver.get_log("browser"), driver.get_log("performance")  # reading drops the earlier pages' logs
    driver.get(url)
    console = driver.get_log("browser")
    errors = [e for e in console if e.get("level") in ("SEVERE", "ERROR")]
    check(not errors, f"{page.name}: console errors {errors}")
    requests = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            requests.append(msg["params"]["request"]["url"])
    foreign = [u for u in requests if u != url and not u.startswith("data:")]
    check(not foreign, f"{page.name}: network requests {foreign}")
    resources = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    check(resources == [], f"{page.name}: resources loaded {resources}")


def count(driver, css):
    return driver.execute_script(f"return document.querySelectorAll({json.dumps(css)}).length")


def text(driver, css):
    return driver.execute_script(
        f"var e=document.querySelector({json.dumps(css)}); return e ? e.textContent : null")


def check_common(driver, name, solution):
    digits = format(solution["objective"], ".10g")
    check(text(driver, "#objective") == digits, f"{name}: objective {text(driver, '#objective')!r} != {digits}")
    check(count(driver, "#policy-table thead th.phase") == solution["period"],
          f"{name}: {count(driver, '#policy-table thead th.phase')} policy columns, L = {solution['period']}")
    check(count(driver, "#convergence > svg.plot circle.mark") > 0, f"{name}: no marks in the convergence plot")
    check(count(driver, "#convergence > svg.plot line.hline") == 1, f"{name}: no tolerance line")
    # The second plot: the same records at the evaluation cycles so far, where they differ.
    history = solution.get("statistics", [])
    cycles = [r for r in history if r.get("sweeps", 0) > 0]
    expect_cycles = any(r["sweeps"] != r["iteration"] for r in cycles)
    drawn = count(driver, "#convergence-cycles svg.plot circle.mark")
    marks = sum((r.get(k) or 0) > 0 for r in cycles for k in ("bound", "residual"))
    check(drawn == (marks if expect_cycles else 0),
          f"{name}: {drawn} marks per evaluation cycle, expected {marks if expect_cycles else 0}")
    if expect_cycles:  # its x axis reaches the last record's cycle count
        right = driver.execute_script(
            "var m=[...document.querySelectorAll('#convergence-cycles svg.plot circle.mark title')]"
            ".map(t => parseFloat(t.textContent.split('(')[1])); return Math.max(...m)")
        check(right == cycles[-1]["sweeps"], f"{name}: the last mark is at cycle {right}, not {cycles[-1]['sweeps']}")
    return expect_cycles
    check(count(driver, "#values svg .mark") > 0, f"{name}: no marks in the values chart")
    # The plots are laid out (a real box on the page), not just present in the markup.
    height = driver.execute_script("return document.querySelector('#convergence svg').getBoundingClientRect().height")
    check(height > 100, f"{name}: the convergence plot is {height} px high")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, type=Path)
    ap.add_argument("--source", required=True, type=Path)
    ap.add_argument("--scratch", required=True, type=Path)
    ap.add_argument("--screenshot", type=Path, help="also write the Figure-1 page's screenshot here")
    args = ap.parse_args()
    selenium = import_selenium()  # first: it may re-run this script under the system python3
    apsolve, apgen = (args.bin / "apsolve").resolve(), (args.bin / "apgen").resolve()
    d = args.scratch.resolve()
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    (d / "models").symlink_to((args.source / "models").resolve())  # the pages name files as given

    # Figure 1: the paper's counterexample, solved by AP-PI.
    fig = "models/figure1.json"
    run(apsolve, fig, "-q", "-o", "figure1-solution.json", cwd=d)
    run(apsolve, "report", "figure1-solution.json", fig, "-o", "figure1.html", "-q", cwd=d)
    fig_sol = json.loads((d / "figure1-solution.json").read_text())
    # The same page straight from a solve (--report), and from --compare.
    run(apsolve, fig, "-q", "--report", "figure1-direct.html", cwd=d)

    # Traffic: --compare's table and a simulation beside the AP-PI solution.
    run(apgen, "traffic", "--rows", "1", "--cols", "2", "--persistence", "2,3", "-o", "traffic.json", cwd=d)
    run(apsolve, "traffic.json", "-q", "-o", "traffic-solution.json", cwd=d)
    run(apsolve, "traffic.json", "--compare", "-q", "-o", "traffic-compare.json", cwd=d)
    run(apsolve, "report", "traffic-solution.json", "traffic.json", "--compare", "traffic-compare.json",
        "--simulate", "--episodes", "200", "--horizon", "200", "-o", "traffic.html", "-q", cwd=d)
    traffic_sol = json.loads((d / "traffic-solution.json").read_text())
    compare = json.loads((d / "traffic-compare.json").read_text())
    run(apsolve, "traffic.json", "--compare", "-q", "--report", "traffic-direct.html", cwd=d)

    # A step-bounded property solved for real: one decision rule per step.
    run(apsolve, fig, "--property", "Rmax=? [ C<=8 ]", "-q", "-o", "bounded-solution.json", cwd=d)
    run(apsolve, "report", "bounded-solution.json", fig, "-o", "bounded.html", "-q", cwd=d)
    bounded_sol = json.loads((d / "bounded-solution.json").read_text())
    run(apsolve, fig, "--property", "Rmax=? [ C<=8 ]", "-q", "--report", "bounded-direct.html", cwd=d)

    # A property's result (the keys a property run adds to its solution).
    prop_sol = dict(fig_sol, property='Pmax=? [ F "goal" ]', result=0.8125, bounds=[0.8125, 0.8125000001])
    (d / "property-solution.json").write_text(json.dumps(prop_sol))
    run(apsolve, "report", "property-solution.json", fig, "-o", "property.html", "-q", cwd=d)

    # Bad input: exit 2, one message naming the file, nothing written.
    broken = dict(compare, rows=[{k: v for k, v in compare["rows"][0].items() if k != "gap"}])
    (d / "broken-compare.json").write_text(json.dumps(broken))
    for what, cmd, names in [
            ("a solution of another model", ["traffic-solution.json", fig], "traffic-solution.json"),
            ("a broken --compare file", ["traffic-solution.json", "traffic.json", "--compare", "broken-compare.json"],
             "broken-compare.json: at /rows/0/gap")]:
        p = run(apsolve, "report", *cmd, "-o", "refused.html", cwd=d, expect=(2,))
        check(names in p.stdout and p.stdout.count("\n") == 1, f"{what}: message {p.stdout!r}")
        check(not (d / "refused.html").exists(), f"{what}: a page was written")
    p = run(apsolve, "report", "figure1-solution.json", fig, "-o", "figure1-solution.json", cwd=d, expect=(2,))
    check("--force" in p.stdout, f"overwriting an input: message {p.stdout!r}")

    driver = open_browser(*selenium)
    try:
        load(driver, d / "figure1.html")
        check_common(driver, "figure1", fig_sol)
        check(count(driver, "#chain svg.chain g.node") > 0, "figure1: the chain is not drawn")
        check(count(driver, "#chain svg.chain path.edge") > 0, "figure1: the chain has no edges")
        check(count(driver, "#policy-table tbody tr") == len(fig_sol["values"]), "figure1: one row per state")
        # The search box filters the table (the page's one script).
        box = driver.find_element("id", "policy-search")
        first = sorted(fig_sol["values"])[0]
        box.send_keys(first)
        visible = driver.execute_script(
            "return [...document.querySelectorAll('#policy-table tbody tr')].filter(r => r.style.display !== 'none').length")
        expected = sum(1 for s in fig_sol["values"] if first.lower() in s.lower())
        check(visible == expected, f"figure1: the filter shows {visible} rows, expected {expected}")
        box.clear()
        driver.execute_script("document.getElementById('policy-search').dispatchEvent(new Event('input'))")
        if args.screenshot:
            driver.set_window_size(1200, 1900)
            driver.execute_script("window.scrollTo(0, 0)")
            driver.save_screenshot(str(args.screenshot))

        load(driver, d / "figure1-direct.html")
        check_common(driver, "figure1 (--report)", fig_sol)
        load(driver, d / "traffic-direct.html")
        traffic_cycles = check_common(driver, "traffic (--compare --report)", traffic_sol)
        check(traffic_cycles, "traffic: AP-PI's sweeps give no plot per evaluation cycle")
        check(count(driver, "#compare table.compare tbody tr") == len(compare["rows"]),
              "traffic (--compare --report): one compare row per method")

        load(driver, d / "traffic.html")
        check_common(driver, "traffic", traffic_sol)
        ran = [r for r in compare["rows"] if "skipped" not in r]
        check(count(driver, "#compare table.compare tbody tr") == len(compare["rows"]), "traffic: one compare row per method")
        check(count(driver, "#compare svg.plot circle.mark") == len(ran), "traffic: one point per method that ran")
        cells = driver.execute_script(
            "return [...document.querySelectorAll('#compare table.compare tbody tr')].map(r => r.cells[1].textContent)")
        for r in ran:
            check(format(r["objective"], ".10g") in cells, f"traffic: {r['method']}'s objective is not in the table")
        check(count(driver, "#simulation svg.plot circle.mark") > 0, "traffic: no simulation plot")
        # The distribution of the 200 episodes' returns, with the exact objective among them.
        bars = driver.execute_script(
            "return [...document.querySelectorAll('#simulation-returns rect.bar title')].map(t => t.textContent)")
        counted = sum(float(b.rsplit(": ", 1)[1]) for b in bars)
        check(len(bars) > 1 and counted == 200, f"traffic: the returns' histogram counts {counted} episodes in {len(bars)} bars")
        lines = driver.execute_script(
            "return [...document.querySelectorAll('#simulation-returns line.vline')].map(l => "
            "[l.getAttribute('class'), l.getBoundingClientRect().left, l.textContent])")
        exact = [x for c, x, t in lines if "s1" in c and t.startswith("exact")]
        interval = sorted(x for c, x, t in lines if "s0" in c)
        check(len(exact) == 1 and len(interval) == 2, f"traffic: exact and interval lines {lines}")
        verdict = text(driver, "#simulation table.kv") or ""
        if len(exact) == 1 and len(interval) == 2:
            # Drawn where the table says: between the interval's lines exactly when "inside".
            between = interval[0] <= exact[0] <= interval[1]
            check(between == ("inside the interval" in verdict),
                  f"traffic: the exact line at {exact[0]} px, interval {interval}, table says {verdict!r}")
            label = format(traffic_sol["objective"], ".6g")
            check(any(t == "exact " + label for c, x, t in lines), f"traffic: no exact line labelled {label}")
        check(count(driver, "#policy .charts svg") == traffic_sol["period"], "traffic: one distribution chart per phase")

        for page in ("bounded.html", "bounded-direct.html"):
            load(driver, d / page)
            steps = bounded_sol["step_policy"]["steps"]
            check(count(driver, "#step-policy-table thead th.step") == len(steps) == 8,
                  f"{page}: {count(driver, '#step-policy-table thead th.step')} step columns, expected 8")
            check(count(driver, "#step-policy-table tbody tr") == len(bounded_sol["values"]),
                  f"{page}: one step row per state")
            # A cell shows the same choice as the policy table wherever the rules agree, and a
            # different one where step 6 leaves the periodic policy's phase 0.
            cells = driver.execute_script(
                "return [...document.querySelectorAll('#step-policy-table tbody tr')].map(r => "
                "[...r.cells].slice(1).map(c => c.textContent))")
            phase = driver.execute_script(
                "return [...document.querySelectorAll('#policy-table tbody tr')].map(r => "
                "[...r.cells].slice(2).map(c => c.textContent))")
            L = bounded_sol["period"]
            for s, row in enumerate(cells):
                for i, cell in enumerate(row):
                    if i < L:
                        check(cell == phase[s][i], f"{page}: step {i} of state {s} is {cell!r}, phase {i}: {phase[s][i]!r}")
                    elif steps[i]["actions"][s] != steps[i - L]["actions"][s]:
                        check(cell != row[i - L], f"{page}: steps {i - L} and {i} of state {s} differ but show {cell!r}")
            check(text(driver, "#property-result") is not None, f"{page}: the result is not shown")

        load(driver, d / "property.html")
        check(text(driver, "#property-result") == "0.8125", "property: the result is not shown")
        check("0.8125000001" in (text(driver, "#property") or ""), "property: the enclosure is not shown")
    finally:
        driver.quit()
    if failures:
        sys.exit(f"report_browser: {len(failures)} check(s) failed")
    print("report_browser: all checks passed")


if __name__ == "__main__":
    main()
