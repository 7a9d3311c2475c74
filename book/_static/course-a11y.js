// Accessibility fixes for the HTML that myst-nb writes (issue 21, item 11).
//
// myst-nb names the summary of a hidden code cell "Toggle hidden content" (aria-label), while
// it shows "Show code cell source" / "Hide code cell source": a name without the visible text
// fails WCAG 2.5.3 (label in name). Dropping the label lets the visible text name it.
document.addEventListener("DOMContentLoaded", () => {
  for (const summary of document.querySelectorAll('summary[aria-label="Toggle hidden content"]')) {
    summary.removeAttribute("aria-label");
  }
  // Sphinx's domain indices (the proof index, prf-prf.html) lay out their entries with a
  // table that has no header cells: it is layout, not data, so say so to assistive technology.
  for (const table of document.querySelectorAll("table.modindextable")) {
    table.setAttribute("role", "presentation");
  }
});
