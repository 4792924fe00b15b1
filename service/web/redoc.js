// The API reference (/redoc): ReDoc, vendored, on this server's OpenAPI. An external
// script, since the page's Content-Security-Policy forbids inline ones; its search runs
// without a web worker (the policy allows workers from this origin only).
Redoc.init("/openapi.json", { disableSearch: false, hideDownloadButton: false }, document.getElementById("redoc"));
