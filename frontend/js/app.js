// The dashboard: one page for every bookmarkable path. It finds who is signed in, then draws
// the screen of the path; a path it does not know, or an id the API answers 404 for, shows
// "not found". The server knows the same paths (backend/pacinglab/api/pages.py).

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

const ROUTES = [
  [/^\/$/, home],
  [/^\/athletes\/(\d+)$/, athletePage],
  [/^\/tests\/(\d+)$/, testPage],
  [/^\/courses$/, coursesPage],
  [/^\/courses\/(\d+)$/, coursePage],
  [/^\/solves\/new$/, newSolvePage],
  [/^\/solves\/(\d+)$/, solvePage],
  [/^\/account$/, accountPage],
];

function header(user) {
  const nav = document.getElementById("nav");
  nav.hidden = !user;
  document.getElementById("signed-in-as").textContent = user ? user.email : "";
}

async function signOut() {
  await api("/auth/logout", { method: "POST" }).catch(() => null);
  window.location.assign("/");
}

const INVITATION = /^\/invitations\/([A-Za-z0-9_-]+)$/;

async function start() {
  const invitation = window.location.pathname.match(INVITATION);
  if (invitation) {
    // Opened before there is an account to sign in with.
    header(null);
    invitationPage(invitation[1], start);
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
  const path = window.location.pathname.replace(/(.)\/+$/, "$1");
  const route = ROUTES.find(([pattern]) => pattern.test(path));
  if (!route) {
    notFound(`There is no page at ${path}.`);
    return;
  }
  const [pattern, screen] = route;
  const id = path.match(pattern)[1];
  try {
    await screen({ user, id: id === undefined ? undefined : Number(id) });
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
