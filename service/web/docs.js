// The interactive API documentation (/docs): Swagger UI, vendored, on this server's
// OpenAPI. An external script, since the page's Content-Security-Policy forbids inline ones.
window.ui = SwaggerUIBundle({
  url: "/openapi.json",
  dom_id: "#swagger-ui",
  deepLinking: true,
  presets: [SwaggerUIBundle.presets.apis],
  layout: "BaseLayout",
});
