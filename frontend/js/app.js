// The dashboard: one page for every bookmarkable path. It finds who is signed in, then draws
// the screen of the path; a path it does not know, or an id the API answers 404 for, shows
// "not found". The paths are the server's (DASHBOARD_PATHS, backend/pacinglab/api/pages.py),
// given to the page in its <meta name="pacinglab-pages">.

import { api, ApiError } from "./api.js";
import { show } from "./dom.js";
import { notFound, problemPage } from "./screens/notfound.js";
import { signIn } from "./screens/signin.js";
import { home } from "./screens/home.js";
import { athletePage } from "./screens/athlete.js";
import { coursesPage, coursePage } from "./screens/courses.js";
import { testPage } from "./screens/labtest.js";
import { newSolvePage } from "./screens/newsolve.js";
import { solvePage } from "./screens/solves.js";
import { accountPage } from "./screens/account.js";
import { invitationPage } from "./screens/invitation.js";

// The screen of each name the server gives its paths (DASHBOARD_PATHS); the invitation's is
// drawn before anyone is signed in.
const SCREENS = {
  home,
  athlete: athletePage,
  test: testPage,
  courses: coursesPage,
  course: coursePage,
  "new-solve": newSolvePage,
  solve: solvePage,
  account: accountPage,
};

// The page's paths (`<meta name="pacinglab-pages">`): each template as a pattern, "{name:int}"
// a whole number and "{name}" one path segment, with the name of its screen.
const PAGES = Object.entries(JSON.parse(document.querySelector('meta[name="pacinglab-pages"]').content)).map(([template, screen]) => {
  const pattern = template.replace(/[.*+?^$()|[\]\\]/g, "\\$&").replace(/\{\w+:int\}/g, "(\\d+)").replace(/\{\w+\}/g, "([A-Za-z0-9_-]+)");
  return { pattern: new RegExp(`^${pattern}$`), screen, numbered: template.includes(":int}") };
});

// The page a path shows, with its id (a number for "{name:int}"), or null.
function pageOf(path) {
  for (const { pattern, screen, numbered } of PAGES) {
    const match = path.match(pattern);
    if (match) return { screen, id: match[1] === undefined ? undefined : numbered ? Number(match[1]) : match[1] };
  }
  return null;
}

function header(user) {
  const nav = document.getElementById("nav");
  nav.hidden = !user;
  document.getElementById("signed-in-as").textContent = user ? user.email : "";
}

async function signOut() {
  await api("/auth/logout", { method: "POST" }).catch(() => null);
  window.location.assign("/");
}

async function start() {
  const path = window.location.pathname.replace(/(.)\/+$/, "$1");
  const page = pageOf(path);
  if (page && page.screen === "invitation") {
    // Opened before there is an account to sign in with.
    header(null);
    invitationPage(page.id, start);
    return;
  }
  let user;
  try {
    user = await api("/users/me");
  } catch (error) {
    if (!(error instanceof ApiError)) throw error;
    header(null);
    if (error.status === 401) signIn(start);
    else problemPage(error);
    return;
  }
  header(user);
  const screen = page && SCREENS[page.screen];
  if (!screen) {
    notFound(`There is no page at ${path}.`);
    return;
  }
  try {
    await screen({ user, id: page.id });
  } catch (error) {
    if (!(error instanceof ApiError)) throw error;
    if (error.status === 404) notFound(error.detail);
    else if (error.status === 401) {
      // The session ended (signed out elsewhere, expired): sign in again, then go on here.
      header(null);
      signIn(start);
    } else problemPage(error);
  }
}

document.getElementById("sign-out").addEventListener("click", signOut);
show("Loading");
start();
