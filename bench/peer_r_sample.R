# R peers of bench/grf-sample.sh: RandomFields::RFsimulate (unconditional,
# and conditional with data) and gstat::krigeSimCE (conditional circulant
# embedding) for the SE field on a road grid.
#   Rscript peer_r_sample.R rf|gstat NX NY DX DY SIGMA2 ELLX ELLY [DATA.csv NUGGET]
# Prints `seconds WALL CPU` or `failed REASON`.  PEER_KERNEL=matern12|
# matern32|matern52 in the environment takes RMmatern (nu 0.5, 1.5, 2.5:
# RandomFields' Matern parametrisation, with sqrt(2 nu), as roaduq's)
# with Aniso = diag(1/ell) instead of RMgauss (RandomFields only).
a <- commandArgs(trailingOnly = TRUE)
what <- a[1]
nx <- as.integer(a[2]); ny <- as.integer(a[3])
dx <- as.numeric(a[4]); dy <- as.numeric(a[5])
s2 <- as.numeric(a[6]); lx <- as.numeric(a[7]); ly <- as.numeric(a[8])
cond <- length(a) >= 10
x <- seq(0, by = dx, length.out = nx); y <- seq(0, by = dy, length.out = ny)
if (cond) {
  d <- read.csv(a[9]); nug <- as.numeric(a[10])
  names(d)[3] <- "value"   # RandomFields would take a column z as a coordinate
}
res <- tryCatch({
  if (what == "rf") {
    suppressMessages(library(RandomFields))
    RFoptions(spConform = FALSE, cPrintlevel = 0, seed = 1)
    # RMgauss is exp(-r^2): Aniso = diag(1/(sqrt(2) ell)) gives the
    # roaduq SE exp(-(dx/ellx)^2/2 - (dy/elly)^2/2)
    nu <- c(matern12 = 0.5, matern32 = 1.5, matern52 = 2.5)[Sys.getenv("PEER_KERNEL", "se")]
    m <- if (is.na(nu)) RMgauss(var = s2, scale = 1,
                 Aniso = diag(c(1 / (sqrt(2) * lx), 1 / (sqrt(2) * ly)))) else
         RMmatern(nu = nu, var = s2, scale = 1, Aniso = diag(c(1 / lx, 1 / ly)))
    if (cond) m <- m + RMnugget(var = nug)
    t <- system.time(if (cond) {
      z <- RFsimulate(m, x = x, y = y, grid = TRUE, data = d)
    } else {
      z <- RFsimulate(m, x = x, y = y, grid = TRUE)
    })
  } else {
    suppressMessages({ library(gstat); library(sp) })
    g <- expand.grid(x = x, y = y); coordinates(g) <- ~x + y
    gridded(g) <- TRUE
    coordinates(d) <- ~x + y
    # Gau is exp(-(h/a)^2): range sqrt(2) ell along the major axis (y,
    # angle 0), ratio ellx/elly
    v <- vgm(psill = s2, model = "Gau", range = sqrt(2) * ly, nugget = nug,
             anis = c(0, lx / ly))
    t <- system.time(z <- krigeSimCE(value ~ 1, d, g, v, n = 1))
  }
  sprintf("seconds %.3f %.3f", t[["elapsed"]], t[["user.self"]] + t[["sys.self"]])
}, error = function(e) paste("failed", gsub("\n", " ", conditionMessage(e))))
cat(substr(res, 1, 200), "\n")
