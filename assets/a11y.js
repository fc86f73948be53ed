/* tlac dashboard, keyboard and screen-reader help that Dash's components cannot declare:
 * - every control of a parameter row (number box, slider thumb and its direct-input box) is named
 *   by the row's label (aria-labelledby="label-<field>"): dcc.Slider renders its thumb without one;
 * - a control whose row shows an error (the server's ConfigError text in .param-error) gets
 *   aria-invalid="true", aria-describedby pointing at the error, and the row the class
 *   param-invalid (red border, app.css);
 * - the skip links move the keyboard focus to their target (not only the scroll position).
 * Only the panel is watched (plotly redraws elsewhere would wake the observer for nothing). */
(function () {
  "use strict";

  function syncRow(row) {
    var label = row.querySelector(".param-label[id]");
    var error = row.querySelector(".param-error");
    var invalid = !!(error && error.textContent.trim());
    row.classList.toggle("param-invalid", invalid);
    var controls = row.querySelectorAll("input, [role=slider]");
    for (var i = 0; i < controls.length; i++) {
      var c = controls[i];
      if (label && c.getAttribute("aria-labelledby") !== label.id && c.type !== "radio" && c.type !== "checkbox") {
        c.setAttribute("aria-labelledby", label.id);
      }
      if (invalid) {
        if (c.getAttribute("aria-invalid") !== "true") c.setAttribute("aria-invalid", "true");
        if (error.id && c.getAttribute("aria-describedby") !== error.id) c.setAttribute("aria-describedby", error.id);
      } else if (c.hasAttribute("aria-invalid")) {
        c.removeAttribute("aria-invalid");
        c.removeAttribute("aria-describedby");
      }
    }
  }

  var pending = false;
  function syncPanel() {
    pending = false;
    var rows = document.querySelectorAll("#panel .param");
    for (var i = 0; i < rows.length; i++) syncRow(rows[i]);
  }
  function schedule() {
    if (!pending) {
      pending = true;
      window.requestAnimationFrame(syncPanel);
    }
  }

  var watched = null;
  function watch() {
    var panel = document.getElementById("panel");
    if (panel && panel !== watched) {
      watched = panel;
      new MutationObserver(schedule).observe(panel, {subtree: true, childList: true, characterData: true});
      schedule();
    }
  }

  document.addEventListener("click", function (ev) {
    var link = ev.target.closest && ev.target.closest("a.skip-link");
    if (!link) return;
    var target = document.getElementById(link.getAttribute("href").slice(1));
    if (!target) return;
    ev.preventDefault();
    if (!target.hasAttribute("tabindex") && !/^(BUTTON|INPUT|SELECT|TEXTAREA|A)$/.test(target.tagName)) {
      target.setAttribute("tabindex", "-1");
    }
    target.focus();
    target.scrollIntoView({block: "nearest"});
  });

  // the page is rendered by Dash after this script runs: wait for the panel, then watch only it
  var finder = new MutationObserver(function () {
    watch();
    if (watched) finder.disconnect();
  });
  finder.observe(document.documentElement, {childList: true, subtree: true});
  watch();
})();
