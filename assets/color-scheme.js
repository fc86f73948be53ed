/* The browser's colour scheme for the server: the figures are built there (app/figures/theme.py
 * recolours them for "dark"). A cookie travels with every callback request; it is updated when
 * the preference changes (the figures follow on their next update, the page's CSS at once). */
(function () {
  "use strict";
  var query = window.matchMedia ? window.matchMedia("(prefers-color-scheme: dark)") : null;
  function store() {
    var scheme = query && query.matches ? "dark" : "light";
    document.cookie = "tlac_color_scheme=" + scheme + "; path=/; SameSite=Strict";
  }
  store();
  if (query && query.addEventListener) query.addEventListener("change", store);
})();
