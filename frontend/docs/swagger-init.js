// Swagger UI for /docs, from local files. "Try it out" with the browser's session sends the
// CSRF cookie back as X-CSRF-Token on writes, as the API asks (docs/api.md).
const root = document.getElementById("swagger-ui");

function csrfToken() {
  const match = document.cookie.match(/(?:^|;\s*)pacinglab_csrf=([^;]*)/);
  return match ? decodeURIComponent(match[1]) : null;
}

window.SwaggerUIBundle({
  url: root.dataset.openapiUrl,
  dom_id: "#swagger-ui",
  layout: "BaseLayout",
  deepLinking: true,
  showExtensions: true,
  showCommonExtensions: true,
  validatorUrl: null,
  presets: [window.SwaggerUIBundle.presets.apis, window.SwaggerUIBundle.SwaggerUIStandalonePreset],
  requestInterceptor: (request) => {
    const token = csrfToken();
    if (token && request.method && request.method.toUpperCase() !== "GET") {
      request.headers["X-CSRF-Token"] = token;
    }
    return request;
  },
});
